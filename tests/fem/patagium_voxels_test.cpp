// The patagium's voxels found in the tiny phantom's CT (1.66 x 1.66 x 2.67 mm voxels, a 1.2 mm fold) from the
// true shoulder, elbow and wrist, against the phantom's own patagium labels; and the refusals.
#include "fem/patagium_voxels.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "phantom/phantom.h"

namespace ivorybill::fem {
namespace {

using ::testing::HasSubstr;

struct Scan {
  phantom::Phantom p;
  LabelMap skin, bone;
  phantom::SpecimenTruth truth;
};

const Scan& tiny_tucked() {
  static const Scan scan = [] {
    phantom::PhantomOptions o;
    o.preset = phantom::Preset::tiny;
    Scan s{phantom::make_phantom(o), {}, {}, {}};
    s.truth = phantom::SpecimenTruth::from_json(s.p.truth);
    s.skin.geometry = s.bone.geometry = s.p.ct.geometry;
    for (std::int16_t v : s.p.ct.voxels) {
      s.skin.voxels.push_back(v > -470 ? 1 : 0);  // midway between air (-1000) and soft tissue (+60)
      s.bone.voxels.push_back(v > 500 ? 1 : 0);
    }
    return s;
  }();
  return scan;
}

TEST(PatagiumVoxels, FindsTheFoldOfBothWingsInTheTinyPhantom) {
  const Scan& s = tiny_tucked();
  for (const std::string wing : {"l", "r"}) {
    const PatagiumVoxels v =
        patagium_voxels(s.p.ct, s.skin, s.bone, wing, s.truth.joint_centre(wing + "_shoulder"),
                        s.truth.joint_centre(wing + "_elbow"), s.truth.joint_centre(wing + "_wrist"));
    // The truth labels a voxel by its centre, so a 1.2 mm sheet marks about one voxel across where the scan's
    // blur spreads the fold over two or three: a found voxel counts as on the fold when it or one of its 26
    // neighbours is a true patagium voxel.
    const auto is_patagium = [&](std::size_t i) {
      return s.p.tissue.voxels[i] == static_cast<std::uint8_t>(phantom::Tissue::patagium);
    };
    const ImageGeometry& g = s.p.ct.geometry;
    std::int64_t truth_total = 0, found_true = 0, near_true = 0;
    for (std::size_t i = 0; i < s.p.tissue.voxels.size(); ++i) truth_total += is_patagium(i);
    for (std::size_t i : v.voxels) {
      found_true += is_patagium(i);
      const auto x = static_cast<std::int64_t>(i) % g.dims[0], y = static_cast<std::int64_t>(i) / g.dims[0] % g.dims[1],
                 z = static_cast<std::int64_t>(i) / (g.dims[0] * g.dims[1]);
      bool near = false;
      for (std::int64_t dz = -1; dz <= 1 && !near; ++dz)
        for (std::int64_t dy = -1; dy <= 1 && !near; ++dy)
          for (std::int64_t dx = -1; dx <= 1 && !near; ++dx) near = is_patagium(g.linear_index(x + dx, y + dy, z + dz));
      near_true += near;
    }
    const double precision = static_cast<double>(near_true) / static_cast<double>(v.voxels.size());
    // Both wings' patagium voxels are in truth_total: one wing's share is about half.
    const double recall = 2.0 * static_cast<double>(found_true) / static_cast<double>(truth_total);
    std::printf(
        "[ patagium voxels ] %s wing: %zu voxels (%lld candidates, %lld pieces), on the fold (within a voxel) %.3f, "
        "recall ~%.3f; "
        "thickness median %.2f mm (p05 %.2f, p95 %.2f), true 1.2 mm\n",
        wing.c_str(), v.voxels.size(), static_cast<long long>(v.candidates), static_cast<long long>(v.pieces),
        precision, recall, v.median_thickness_mm, v.p05_thickness_mm, v.p95_thickness_mm);
    EXPECT_GT(precision, 0.8);                      // 0.88 on both wings
    EXPECT_GT(recall, 0.9);                         // 0.98
    EXPECT_NEAR(v.median_thickness_mm, 1.2, 0.25);  // 1.31
  }
}

TEST(PatagiumVoxels, RefusesCollinearJointsAFoldThatIsNotThereAndBadOptions) {
  const Scan& s = tiny_tucked();
  const glm::dvec3 sh = s.truth.joint_centre("l_shoulder"), wr = s.truth.joint_centre("l_wrist");
  try {
    patagium_voxels(s.p.ct, s.skin, s.bone, "l", sh, 0.5 * (sh + wr), wr);
    FAIL() << "collinear joints were accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("collinear"));
  }
  PatagiumVoxelOptions thin;
  thin.max_thickness_mm = 0.2;  // thinner than the fold: nothing qualifies
  try {
    patagium_voxels(s.p.ct, s.skin, s.bone, "l", sh, s.truth.joint_centre("l_elbow"), wr, thin);
    FAIL() << "a 0.2 mm limit found a fold";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no skin fold between the shoulder, elbow and wrist"));
    EXPECT_THAT(e.what(), HasSubstr("max_thickness_mm 0.2"));
  }
  PatagiumVoxelOptions bad;
  bad.tissue_hu = -2000;
  EXPECT_THROW(patagium_voxels(s.p.ct, s.skin, s.bone, "l", sh, s.truth.joint_centre("l_elbow"), wr, bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::fem
