#include "surface/isosurface.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/mesh_metrics.h"
#include "surface/surface_distance.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

using testing::pi;

class SphereIsosurface : public ::testing::TestWithParam<IsosurfaceMethod> {};

TEST_P(SphereIsosurface, AreaVolumeTopologyAndDistance) {
  const testing::Sphere sphere = testing::unit_test_sphere();
  const Volume volume = testing::sphere_volume(testing::sphere_geometry(), {sphere});
  IsosurfaceOptions options;
  options.method = GetParam();
  const TriMesh mesh = extract_isosurface(volume, options);
  const MeshMetrics m = compute_mesh_metrics(mesh);
  const double r = sphere.radius;
  EXPECT_NEAR(m.area_mm2, 4.0 * pi * r * r, 0.01 * 4.0 * pi * r * r);
  EXPECT_NEAR(m.enclosed_volume_mm3, 4.0 / 3.0 * pi * r * r * r, 0.01 * 4.0 / 3.0 * pi * r * r * r);
  EXPECT_GT(m.enclosed_volume_mm3, 0.0) << "triangles must be CCW seen from outside";
  EXPECT_TRUE(m.closed);
  EXPECT_TRUE(m.edge_manifold);
  EXPECT_TRUE(m.vertex_manifold);
  EXPECT_TRUE(m.consistently_oriented);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_EQ(m.components, 1);
  EXPECT_EQ(m.degenerate_triangles, 0);
  const SurfaceDistanceStats d = distance_to_sdf(
      mesh, [&](const glm::dvec3& p) { return testing::spheres_sdf({sphere}, p); }, 1.0);
  EXPECT_LT(d.mean_voxels, 0.02);
  EXPECT_LT(d.max_voxels, 0.1);
}

INSTANTIATE_TEST_SUITE_P(Methods, SphereIsosurface,
                         ::testing::Values(IsosurfaceMethod::flying_edges, IsosurfaceMethod::openvdb),
                         [](const auto& info) { return to_string(info.param); });

// Anisotropic spacing with a rotation (det +1) and with a reflection (det -1): vertices must land on the
// true sphere in mm LPS, and the triangles must stay outward.
class OrientedGeometry : public ::testing::TestWithParam<std::tuple<IsosurfaceMethod, bool>> {};

TEST_P(OrientedGeometry, VerticesInMmLpsAndOutward) {
  const auto [method, reflect] = GetParam();
  ImageGeometry g;
  g.dims = {40, 60, 34};
  g.spacing = {0.9, 0.6, 1.2};
  // Columns: i along +S-ish rotated, j, k; a rotation by 30° about L, then an optional flip of k.
  const double c = std::cos(pi / 6), s = std::sin(pi / 6);
  g.direction = glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, c, s), glm::dvec3(0, -s, c) * (reflect ? -1.0 : 1.0));
  g.origin = {100.0, -50.0, 30.0};
  const glm::dvec3 centre = g.index_to_physical(glm::dvec3(19.3, 30.6, 16.2));
  const testing::Sphere sphere{centre, 12.0};
  const Volume volume = testing::sphere_volume(g, {sphere});
  IsosurfaceOptions options;
  options.method = method;
  const TriMesh mesh = extract_isosurface(volume, options);
  double worst = 0.0;
  for (const auto& p : mesh.vertices) worst = std::max(worst, std::abs(testing::spheres_sdf({sphere}, p)));
  EXPECT_LT(worst, 0.05);  // mm
  const MeshMetrics m = compute_mesh_metrics(mesh);
  const double v = 4.0 / 3.0 * pi * 12.0 * 12.0 * 12.0;
  EXPECT_NEAR(m.enclosed_volume_mm3, v, 0.01 * v);
  EXPECT_TRUE(m.closed);
  EXPECT_EQ(m.euler_characteristic, 2);
}

INSTANTIATE_TEST_SUITE_P(Methods, OrientedGeometry,
                         ::testing::Combine(::testing::Values(IsosurfaceMethod::flying_edges, IsosurfaceMethod::openvdb),
                                            ::testing::Bool()),
                         [](const auto& info) {
                           return to_string(std::get<0>(info.param)) + (std::get<1>(info.param) ? "_reflected" : "_rotated");
                         });

TEST(Isosurface, TwoSpheresGiveTwoComponents) {
  const std::vector<testing::Sphere> spheres = {{{-12.0, 0.2, 0.1}, 8.0}, {{12.0, -0.3, 0.4}, 6.0}};
  const Volume volume = testing::sphere_volume(testing::sphere_geometry(), spheres);
  for (auto method : {IsosurfaceMethod::flying_edges, IsosurfaceMethod::openvdb}) {
    IsosurfaceOptions options;
    options.method = method;
    const MeshMetrics m = compute_mesh_metrics(extract_isosurface(volume, options));
    EXPECT_EQ(m.components, 2) << to_string(method);
    EXPECT_EQ(m.euler_characteristic, 4) << to_string(method);
    EXPECT_TRUE(m.closed) << to_string(method);
  }
}

TEST(Isosurface, OpenvdbAdaptivityReducesTriangles) {
  const Volume volume = testing::sphere_volume(testing::sphere_geometry(), {testing::unit_test_sphere()});
  IsosurfaceOptions options;
  options.method = IsosurfaceMethod::openvdb;
  const auto uniform = extract_isosurface(volume, options).triangle_count();
  // Adaptivity is strong: 0.1 already takes this sphere from ~15 k to ~1 k triangles, at ~3 % volume.
  options.openvdb_adaptivity = 0.1;
  const TriMesh adaptive = extract_isosurface(volume, options);
  EXPECT_LT(adaptive.triangle_count(), uniform / 5);
  const double v = 4.0 / 3.0 * pi * 8000.0;
  const MeshMetrics m = compute_mesh_metrics(adaptive);
  EXPECT_NEAR(m.enclosed_volume_mm3, v, 0.05 * v);
  EXPECT_TRUE(m.closed);
  EXPECT_TRUE(m.consistently_oriented);
}

TEST(Isosurface, ObjectTouchingTheBorderIsClosedByOpenvdb) {
  // A sphere cut by the scan boundary: OpenVDB treats outside the scan as outside the solid.
  ImageGeometry g = testing::sphere_geometry();
  const Volume volume = testing::sphere_volume(g, {{{-25.0, 0.1, 0.2}, 10.0}});
  IsosurfaceOptions options;
  options.method = IsosurfaceMethod::openvdb;
  const MeshMetrics m = compute_mesh_metrics(extract_isosurface(volume, options));
  EXPECT_TRUE(m.closed);
  EXPECT_EQ(m.euler_characteristic, 2);
}

TEST(Isosurface, EmptySurfaceNamesTheIsovalueAndTheRange) {
  const Volume volume = testing::sphere_volume(testing::sphere_geometry(), {testing::unit_test_sphere()});
  for (auto method : {IsosurfaceMethod::flying_edges, IsosurfaceMethod::openvdb}) {
    IsosurfaceOptions options;
    options.method = method;
    options.isovalue_hu = 2000;
    try {
      extract_isosurface(volume, options);
      FAIL() << "expected InvalidInputError";
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find("isovalue 2000 HU selects no surface; field range is -1000…1000"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Isosurface, BadOptionsAndThinVolumes) {
  IsosurfaceOptions options;
  options.openvdb_adaptivity = 1.5;
  EXPECT_FALSE(options.validate().empty());
  Volume volume;
  volume.geometry.dims = {1, 10, 10};
  volume.voxels.resize(100);
  EXPECT_THROW(extract_isosurface(volume, {}), InvalidInputError);
  EXPECT_THROW(parse_isosurface_method("marching_cubes"), ConfigError);
  EXPECT_EQ(parse_isosurface_method("openvdb"), IsosurfaceMethod::openvdb);
}

TEST(Isosurface, ProgressCanCancel) {
  const Volume volume = testing::sphere_volume(testing::sphere_geometry(), {testing::unit_test_sphere()});
  for (auto method : {IsosurfaceMethod::flying_edges, IsosurfaceMethod::openvdb}) {
    IsosurfaceOptions options;
    options.method = method;
    EXPECT_THROW(extract_isosurface(volume, options, [](std::string_view, double) { return false; }),
                 CancelledError);
  }
}

}  // namespace
}  // namespace ivorybill::surface
