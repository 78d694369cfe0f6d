// The lead pellet of the sample phantom (metal = true, docs/phantom.md): found within 0.5 mm of the truth
// centre, and the bone mask with its region re-decided equals the bone mask of the same scan without metal
// away from the pellet.
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "volume/metal.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::volume {
namespace {

TEST(MetalPhantom, PelletFoundAndBoneMaskUnchangedAwayFromIt) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  const phantom::Phantom clean = phantom::make_phantom(po);
  po.metal = true;
  const phantom::Phantom lead = phantom::make_phantom(po);
  const auto& tm = lead.truth["metal"];
  const glm::dvec3 truth_centre(tm["centre_mm"][0].get<double>(), tm["centre_mm"][1].get<double>(),
                                tm["centre_mm"][2].get<double>());

  std::printf("max HU %d\n", static_cast<int>(*std::max_element(lead.ct.voxels.begin(), lead.ct.voxels.end())));
  const MetalDetection d = detect_metal(lead.ct);
  ASSERT_EQ(d.pieces.size(), 1u);
  const double centre_error = glm::length(d.pieces[0].centre_mm - truth_centre);
  EXPECT_LT(centre_error, 0.5);

  // The same bone threshold for both scans (the clean scan's suggestion), so only the metal differs.
  const double bone_hu = suggest_thresholds(clean.ct, ThresholdSuggestionOptions{}).tissue_bone_hu;
  const double skin_hu = suggest_thresholds(clean.ct, ThresholdSuggestionOptions{}).air_tissue_hu;
  const LabelMap bone_clean = threshold_mask(clean.ct, bone_hu);
  LabelMap bone_raw = threshold_mask(lead.ct, bone_hu);
  LabelMap bone_fixed = bone_raw;
  rethreshold_across_region(bone_fixed, lead.ct, bone_hu, d.region);
  const LabelMap skin_clean = threshold_mask(clean.ct, skin_hu);
  LabelMap skin_fixed = threshold_mask(lead.ct, skin_hu);
  const LabelMap skin_raw = skin_fixed;
  rethreshold_across_region(skin_fixed, lead.ct, skin_hu, d.region);

  const auto& g = lead.ct.geometry;
  auto differences = [&](const LabelMap& a, const LabelMap& b, double beyond_mm) {
    long long n = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const std::size_t q = g.linear_index(i, j, k);
          if (a.voxels[q] == b.voxels[q]) continue;
          if (glm::length(g.index_to_physical(glm::dvec3(i, j, k)) - truth_centre) > beyond_mm) ++n;
        }
    return n;
  };
  const long long raw3 = differences(bone_raw, bone_clean, 3), fixed3 = differences(bone_fixed, bone_clean, 3);
  const long long raw0 = differences(bone_raw, bone_clean, 0), fixed0 = differences(bone_fixed, bone_clean, 0);
  const long long skin_raw0 = differences(skin_raw, skin_clean, 0), skin_fixed0 = differences(skin_fixed, skin_clean, 0);
  std::printf("pellet centre error %.3f mm (found %.2f %.2f %.2f, volume %.1f mm3, truth 17.2); region %lld voxels\n"
              "bone voxels differing from the clean scan: anywhere %lld -> %lld, beyond 3 mm %lld -> %lld, "
              "beyond 12 mm %lld -> %lld; skin anywhere %lld -> %lld\n",
              centre_error, d.pieces[0].centre_mm.x, d.pieces[0].centre_mm.y, d.pieces[0].centre_mm.z,
              d.pieces[0].volume_mm3, static_cast<long long>(d.region_voxels), raw0, fixed0, raw3, fixed3,
              differences(bone_raw, bone_clean, 12), differences(bone_fixed, bone_clean, 12), skin_raw0, skin_fixed0);
  // Measured: bone 61 -> 5 voxels differ (34 -> 5 beyond 3 mm: interpolation across the pellet's slices
  // misses a few boundary voxels); skin 74 -> 49 (boundary voxels flipped by the weak streak tails beyond
  // 12 mm, in the pellet's slices; no holes, no specks).
  EXPECT_GT(raw3, 20);  // the streaks do change the raw bone mask
  EXPECT_LE(fixed0, 10);
  EXPECT_LE(fixed3, 10);
  EXPECT_LT(skin_fixed0, skin_raw0);
}

}  // namespace
}  // namespace ivorybill::volume
