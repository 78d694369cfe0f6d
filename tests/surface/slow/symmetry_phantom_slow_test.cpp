// The symmetry plane of the phantom (tiny preset, both poses) against its true midsagittal plane: the
// body frame's y = 0 plane, normal truth.axes.left, through the midline joints (root). Surfaces are the
// isosurfaces of the true signed distances sampled on the scan grid (the CT pipeline is tested elsewhere),
// so the keel's 4 deg yaw is the only asymmetry and the robust loss must see past it.
// Needs ivorybill_phantom and ivorybill_surface (tests/surface/slow, labelled slow).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "phantom/phantom.h"
#include "surface/isosurface.h"
#include "surface/mirror_mesh.h"
#include "surface/mesh_metrics.h"
#include "surface/surface_distance.h"
#include "surface/symmetry_plane.h"

namespace ivorybill::surface {
namespace {

// HU-like field 1000 tanh(-sdf / voxel): the 0 HU isosurface is the true surface.
template <class Sdf>
Volume sdf_field(const ImageGeometry& g, const Sdf& sdf, double voxel_mm) {
  Volume v;
  v.geometry = g;
  v.voxels.resize(static_cast<std::size_t>(g.voxel_count()));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, g.dims[2]), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i)
          v.at(i, j, k) = static_cast<std::int16_t>(
              std::lround(1000.0 * std::tanh(-sdf(g.index_to_physical(glm::dvec3(i, j, k))) / voxel_mm)));
  });
  return v;
}

void check_pose(phantom::Pose pose) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::tiny;
  po.pose = pose;
  const phantom::Phantom ph = phantom::make_phantom(po);
  const auto truth = phantom::SpecimenTruth::from_json(ph.truth);
  const ImageGeometry& g = ph.ct.geometry;
  const double voxel = distance_voxel_size_mm(g);
  IsosurfaceOptions iso;
  iso.isovalue_hu = 0.0;
  const TriMesh skin =
      extract_isosurface(sdf_field(g, [&](const glm::dvec3& p) { return truth.skin_signed_distance(p); }, voxel), iso);
  const TriMesh bone =
      extract_isosurface(sdf_field(g, [&](const glm::dvec3& p) { return truth.bone_signed_distance(p); }, voxel), iso);
  const auto& left = ph.truth.at("axes").at("left");
  const Plane true_plane{glm::normalize(glm::dvec3(left[0].get<double>(), left[1].get<double>(), left[2].get<double>())),
                         truth.joint_centre("root")};
  SymmetryPlaneOptions o;
  o.voxel_size_mm = voxel;
  const auto r = fit_symmetry_plane(std::vector<const TriMesh*>{&skin, &bone}, o);
  const double angle = plane_angle_deg(true_plane, r.plane), offset = plane_offset_mm(true_plane, r.plane);
  std::printf("phantom tiny %s: %zu + %zu triangles; angle %.4f deg, offset %.4f mm (%.4f voxels), median %.3f mm, "
              "rms %.3f mm, %d rounds, PCA start %.2f deg off; skeleton asymmetry p95 %.2f mm max %.2f mm\n",
              phantom::to_string(pose).c_str(), skin.triangle_count(), bone.triangle_count(), angle, offset,
              offset / voxel, r.median_abs_residual_mm, r.rms_residual_mm, r.iterations, r.start_to_final_deg,
              r.asymmetry[1].summary.p95_mm, r.asymmetry[1].summary.max_mm);
  EXPECT_LT(angle, 0.5);
  EXPECT_LT(offset, 0.5 * voxel);
  EXPECT_GT(r.plane.normal.x, 0.99);  // toward +x, the bird's left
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
