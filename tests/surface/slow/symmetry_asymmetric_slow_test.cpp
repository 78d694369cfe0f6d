// The symmetry plane of the tiny phantom when it is not symmetric: one wing posed differently (its
// vertices turned rigidly about the left shoulder joint by 20, 45 and 70 deg, about the anterior axis -
// raised - and about the dorsal axis - swept), one wing lost (damage), and one side of the body distorted.
// The plane must stay within 0.5 deg and half a voxel of the true midsagittal plane (the truth's root joint
// and axes.left) and be found without failure; the asymmetry must show where the wing moved; a distorted
// body makes the plane untrustworthy for mirroring. Surfaces: isosurfaces of the true signed distances
// (symmetry_phantom_meshes.h).
#include <cstdio>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/symmetry_plane.h"
#include "symmetry_phantom_meshes.h"

namespace ivorybill::surface {
namespace {

using testing::PhantomSurfaces;

const PhantomSurfaces& surfaces(phantom::Pose pose) {
  static std::optional<PhantomSurfaces> tucked, spread;
  auto& s = pose == phantom::Pose::tucked ? tucked : spread;
  if (!s) s = testing::phantom_surfaces(phantom::Preset::tiny, pose);
  return *s;
}

SymmetryPlaneResult fit(const PhantomSurfaces& s, const TriMesh& skin, const TriMesh& bone) {
  SymmetryPlaneOptions o;
  o.voxel_size_mm = s.voxel_mm;
  return fit_symmetry_plane(std::vector<const TriMesh*>{&skin, &bone}, o);
}

void print(const std::string& name, const PhantomSurfaces& s, const SymmetryPlaneResult& r) {
  std::printf(
      "%-26s angle %.4f deg, offset %.4f mm; inliers %.3f (body %.3f), inlier RMS %.3f voxels, stability %.4f deg, "
      "%s; skin beyond 2 voxels %.1f %% in %zu regions\n",
      name.c_str(), plane_angle_deg(s.truth_plane, r.plane), plane_offset_mm(s.truth_plane, r.plane), r.inlier_fraction,
      r.body_inlier_fraction, r.inlier_rms_mm / r.voxel_size_mm, r.stability_deg,
      r.trust.trustworthy ? "trustworthy" : "not trustworthy", 100.0 * r.asymmetry_regions[0].area_fraction_beyond,
      r.asymmetry_regions[0].region_count);
  for (const auto& c : r.candidates)
    std::printf("    candidate from %s: support %.3f, %.2f deg from the plane, %.2f deg from the truth\n",
                c.start.c_str(), c.inlier_fraction, c.angle_to_best_deg,
                plane_angle_deg(s.truth_plane, Plane{c.normal, s.truth_plane.point}));
}

enum class Axis { anterior, dorsal };
struct WingCase {
  phantom::Pose pose;
  Axis axis;
  double angle_deg;
};

std::string case_name(const WingCase& c) {
  return phantom::to_string(c.pose) + (c.axis == Axis::anterior ? " raised " : " swept ") +
         std::to_string(static_cast<int>(c.angle_deg)) + " deg";
}

class WingPosedDifferently : public ::testing::TestWithParam<WingCase> {};

TEST_P(WingPosedDifferently, PlaneWithinHalfDegreeAndAsymmetryOnTheWings) {
  const WingCase& c = GetParam();
  const PhantomSurfaces& s = surfaces(c.pose);
  const glm::dvec3 axis = c.axis == Axis::anterior ? s.anterior : s.dorsal;
  const TriMesh skin = testing::wing_turned(s.skin, s.left_shoulder, s.left, axis, c.angle_deg);
  const TriMesh bone = testing::wing_turned(s.bone, s.left_shoulder, s.left, axis, c.angle_deg);
  const SymmetryPlaneResult r = fit(s, skin, bone);
  print(case_name(c), s, r);
  EXPECT_LT(plane_angle_deg(s.truth_plane, r.plane), 0.5);
  EXPECT_LT(plane_offset_mm(s.truth_plane, r.plane), 0.5 * s.voxel_mm);
  EXPECT_GT(r.plane.normal.x, 0.99);  // toward +x, the bird's left
  EXPECT_TRUE(r.trust.trustworthy) << (r.trust.reasons.empty() ? "" : r.trust.reasons.front());
  // The wings disagree: a large part of the skin lies beyond the threshold, in regions on both sides (the
  // moved left wing and the right wing whose mirror image moved away).
  const AsymmetrySummary& a = r.asymmetry_regions[0];
  EXPECT_GT(a.area_fraction_beyond, 0.03);
  ASSERT_FALSE(a.regions.empty());
  bool left = false, right = false;
  for (const auto& g : a.regions) (g.side_mm > 0.0 ? left : right) = true;
  EXPECT_TRUE(left && right);
  // Beyond the left shoulder the regions sit lateral of it (the wing), not on the body.
  EXPECT_GT(std::abs(glm::dot(a.regions.front().centroid_mm - s.truth_plane.point, s.left)),
            0.5 * glm::dot(s.left_shoulder - s.truth_plane.point, s.left));
}

INSTANTIATE_TEST_SUITE_P(
    SymmetryAsymmetric, WingPosedDifferently,
    ::testing::Values(
        WingCase{phantom::Pose::spread, Axis::anterior, 20.0}, WingCase{phantom::Pose::spread, Axis::anterior, 45.0},
        WingCase{phantom::Pose::spread, Axis::anterior, 70.0}, WingCase{phantom::Pose::spread, Axis::dorsal, 20.0},
        WingCase{phantom::Pose::spread, Axis::dorsal, 45.0}, WingCase{phantom::Pose::spread, Axis::dorsal, 70.0},
        WingCase{phantom::Pose::tucked, Axis::anterior, 20.0}, WingCase{phantom::Pose::tucked, Axis::anterior, 45.0},
        WingCase{phantom::Pose::tucked, Axis::anterior, 70.0}, WingCase{phantom::Pose::tucked, Axis::dorsal, 20.0},
        WingCase{phantom::Pose::tucked, Axis::dorsal, 45.0}, WingCase{phantom::Pose::tucked, Axis::dorsal, 70.0}),
    [](const ::testing::TestParamInfo<WingCase>& info) {
      std::string name = case_name(info.param);  // "spread raised 20 deg" -> "spread_raised_20_deg"
      for (char& ch : name)
        if (ch == ' ') ch = '_';
      return name;
    });

TEST(SymmetryAsymmetric, WingRemovedLeavesThePlaneAndShowsTheIntactWing) {
  for (auto pose : {phantom::Pose::spread, phantom::Pose::tucked}) {
    const PhantomSurfaces& s = surfaces(pose);
    const TriMesh skin = testing::wing_removed(s.skin, s.left_shoulder, s.left);
    const TriMesh bone = testing::wing_removed(s.bone, s.left_shoulder, s.left);
    const SymmetryPlaneResult r = fit(s, skin, bone);
    print(phantom::to_string(pose) + " wing removed", s, r);
    EXPECT_LT(plane_angle_deg(s.truth_plane, r.plane), 0.5);
    EXPECT_LT(plane_offset_mm(s.truth_plane, r.plane), 0.5 * s.voxel_mm);
    EXPECT_TRUE(r.trust.trustworthy) << (r.trust.reasons.empty() ? "" : r.trust.reasons.front());
    // The largest disagreeing region is the intact right wing, whose mirror image lands where nothing is.
    const AsymmetrySummary& a = r.asymmetry_regions[0];
    ASSERT_FALSE(a.regions.empty());
    EXPECT_LT(a.regions.front().side_mm, -0.5 * glm::dot(s.left_shoulder - s.truth_plane.point, s.left));
  }
}

// The left half sheared dorsally, by nothing at the midline to 2 voxels at the shoulder and beyond (a
// specimen that set crooked): the plane is still found, but it tilts (about 0.7 deg) and the two sides
// agree only loosely - not trustworthy to mirror one onto the other.
TEST(SymmetryAsymmetric, ShearedSideIsFoundButNotTrustworthy) {
  const PhantomSurfaces& s = surfaces(phantom::Pose::spread);
  const double shoulder = glm::dot(s.left_shoulder - s.truth_plane.point, s.left);
  auto shear = [&](TriMesh m) {
    for (auto& v : m.vertices) {
      const double lateral = glm::dot(v - s.truth_plane.point, s.left);
      if (lateral > 0.0) v += 2.0 * s.voxel_mm * std::min(1.0, lateral / shoulder) * s.dorsal;
    }
    return m;
  };
  const SymmetryPlaneResult r = fit(s, shear(s.skin), shear(s.bone));
  print("spread, left half sheared", s, r);
  for (const auto& reason : r.trust.reasons) std::printf("  not trustworthy: %s\n", reason.c_str());
  EXPECT_LT(plane_angle_deg(s.truth_plane, r.plane), 1.5);
  EXPECT_FALSE(r.trust.trustworthy);
  ASSERT_FALSE(r.trust.reasons.empty());
  EXPECT_NE(r.trust.reasons.front().find("max_inlier_rms_voxels"), std::string::npos);
  EXPECT_GT(r.inlier_rms_mm / r.voxel_size_mm, 0.5);
}

}  // namespace
}  // namespace ivorybill::surface
