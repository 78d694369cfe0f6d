#include "surface/surface_distance.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

TEST(SurfaceDistance, ScaledSphereHasKnownDistance) {
  // Vertices on a sphere of radius 10.5 against a true radius 10: every vertex is 0.5 mm off; interior
  // samples a little less (chords lie inside the sphere).
  const testing::Sphere truth{{1, 2, 3}, 10.0};
  const TriMesh mesh = testing::icosphere({truth.centre, 10.5}, 5);
  const SurfaceDistanceStats d =
      distance_to_sdf(mesh, [&](const glm::dvec3& p) { return testing::spheres_sdf({truth}, p); }, 0.25);
  EXPECT_NEAR(d.max_mm, 0.5, 1e-9);
  EXPECT_NEAR(d.mean_mm, 0.5, 0.01);
  EXPECT_NEAR(d.p95_mm, 0.5, 0.01);
  EXPECT_NEAR(d.mean_voxels, d.mean_mm / 0.25, 1e-12);
  EXPECT_EQ(d.samples, mesh.vertices.size() + 3 * mesh.triangles.size());
  EXPECT_EQ(d.to_json()["samples"], d.samples);
}

TEST(SurfaceDistance, AreaWeightingAndPercentile) {
  // A plane sdf (z) on two triangles: a large one at z = 0 and a small one at z = 1. The p95 stays at 0
  // because the small one has far less than 5 % of the area; the max sees it.
  TriMesh m;
  m.vertices = {{0, 0, 0}, {100, 0, 0}, {0, 100, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const auto d = distance_to_sdf(m, [](const glm::dvec3& p) { return p.z; }, 1.0);
  EXPECT_DOUBLE_EQ(d.p95_mm, 0.0);
  EXPECT_DOUBLE_EQ(d.max_mm, 1.0);
  EXPECT_NEAR(d.mean_mm, 1.0 / 10001.0, 1e-9);
}

TEST(SurfaceDistance, VoxelSizeIsTheGeometricMean) {
  ImageGeometry g;
  g.spacing = {0.5, 1.0, 2.0};
  EXPECT_DOUBLE_EQ(distance_voxel_size_mm(g), 1.0);
}

TEST(SurfaceDistance, BadInput) {
  auto zero = [](const glm::dvec3&) { return 0.0; };
  EXPECT_THROW(distance_to_sdf(TriMesh{}, zero, 1.0), InvalidInputError);
  EXPECT_THROW(distance_to_sdf(testing::cube_mesh(), zero, 0.0), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
