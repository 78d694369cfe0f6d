// The symmetry plane of the phantom (tiny preset, both poses) against its true midsagittal plane: the
// body frame's y = 0 plane, normal truth.axes.left, through the midline joints (root). Surfaces are the
// isosurfaces of the true signed distances sampled on the scan grid (symmetry_phantom_meshes.h), so the
// keel's 4 deg yaw is the only asymmetry and the fit must see past it.
// Needs ivorybill_phantom and ivorybill_surface (tests/surface/slow, labelled slow).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "surface/mesh_metrics.h"
#include "surface/mirror_mesh.h"
#include "surface/symmetry_plane.h"
#include "symmetry_phantom_meshes.h"

namespace ivorybill::surface {
namespace {

void check_pose(phantom::Pose pose) {
  const testing::PhantomSurfaces s = testing::phantom_surfaces(phantom::Preset::tiny, pose);
  const TriMesh& skin = s.skin;
  const TriMesh& bone = s.bone;
  const Plane& true_plane = s.truth_plane;
  const double voxel = s.voxel_mm;
  SymmetryPlaneOptions o;
  o.voxel_size_mm = voxel;
  const auto r = fit_symmetry_plane(std::vector<const TriMesh*>{&skin, &bone}, o);
  const double angle = plane_angle_deg(true_plane, r.plane), offset = plane_offset_mm(true_plane, r.plane);
  std::printf(
      "phantom tiny %s: %zu + %zu triangles; angle %.4f deg, offset %.4f mm (%.4f voxels), median %.3f mm, "
      "rms %.3f mm, %d rounds, start %.2f deg off; inliers %.3f (body %.3f), stability %.4f deg; skeleton "
      "asymmetry p95 %.2f mm max %.2f mm\n",
      phantom::to_string(pose).c_str(), skin.triangle_count(), bone.triangle_count(), angle, offset, offset / voxel,
      r.median_abs_residual_mm, r.rms_residual_mm, r.iterations, r.start_to_final_deg, r.inlier_fraction,
      r.body_inlier_fraction, r.stability_deg, r.asymmetry[1].summary.p95_mm, r.asymmetry[1].summary.max_mm);
  EXPECT_LT(angle, 0.5);
  EXPECT_LT(offset, 0.5 * voxel);
  EXPECT_GT(r.plane.normal.x, 0.99);  // toward +x, the bird's left
  EXPECT_TRUE(r.trust.trustworthy);
  EXPECT_GT(r.inlier_fraction, 0.9);
  EXPECT_LT(r.asymmetry_regions[0].area_fraction_beyond, 0.01);  // the skin agrees with its mirror image
  // The keel (yawed 4 deg) is the asymmetric part: the skeleton's mirror distance exceeds the skin's.
  EXPECT_GT(r.asymmetry[1].summary.max_mm, r.asymmetry[0].summary.max_mm);

  // The skin with its left side rebuilt from the right: closed, and exactly symmetric.
  const TriMesh mirrored = mirror_half(skin, r.plane, KeepSide::negative);
  const auto mm = compute_mesh_metrics(mirrored);
  EXPECT_TRUE(mm.closed);
  EXPECT_NEAR(mm.enclosed_volume_mm3, mesh_signed_volume_mm3(skin), 0.01 * mesh_signed_volume_mm3(skin));
}

TEST(SymmetryPhantom, TinyTuckedWithinHalfDegreeAndHalfVoxel) { check_pose(phantom::Pose::tucked); }
TEST(SymmetryPhantom, TinySpreadWithinHalfDegreeAndHalfVoxel) { check_pose(phantom::Pose::spread); }

}  // namespace
}  // namespace ivorybill::surface
