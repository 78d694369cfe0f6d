#include "surface/decimation.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

using testing::pi;

TriMesh sphere_isosurface() {
  return extract_isosurface(testing::sphere_volume(testing::sphere_geometry(), {testing::unit_test_sphere()}), {});
}

TEST(Decimation, ReachesTargetAndKeepsVolume) {
  const TriMesh mesh = sphere_isosurface();
  ASSERT_GT(mesh.triangle_count(), 15000u);
  DecimationOptions options;
  options.target_triangles = 2000;
  const DecimationResult r = decimate(mesh, options);
  EXPECT_LE(r.triangles_after, 2000);
  EXPECT_GE(r.triangles_after, 1990);
  EXPECT_EQ(r.triangles_before, static_cast<std::int64_t>(mesh.triangle_count()));
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  const double v = 4.0 / 3.0 * pi * 8000.0;
  EXPECT_NEAR(m.enclosed_volume_mm3, v, 0.01 * v);
  EXPECT_TRUE(m.closed);
  EXPECT_TRUE(m.edge_manifold);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_GT(r.error_mm, 0.0);
  EXPECT_LT(r.error_mm, 1.0);
  EXPECT_EQ(r.to_json()["triangles_after"], r.triangles_after);
}

TEST(Decimation, ReductionKeepsTheRestFraction) {
  const TriMesh mesh = sphere_isosurface();
  DecimationOptions options;
  options.reduction = 0.9;
  const DecimationResult r = decimate(mesh, options);
  const double target = 0.1 * mesh.triangle_count();
  EXPECT_EQ(r.target_triangles, std::llround(target));
  EXPECT_NEAR(static_cast<double>(r.triangles_after), target, 10.0);
}

TEST(Decimation, ErrorLimitStopsEarly) {
  const TriMesh mesh = sphere_isosurface();
  DecimationOptions options;
  options.reduction = 0.99;
  options.max_error_mm = 0.01;
  const DecimationResult r = decimate(mesh, options);
  EXPECT_GT(r.triangles_after, r.target_triangles);
  EXPECT_LE(r.error_mm, 0.01 + 1e-6);
}

TEST(Decimation, TriangleSoupIsWeldedFirst) {
  const TriMesh indexed = testing::icosphere({{0, 0, 0}, 10.0}, 4);
  TriMesh soup;
  for (const auto& t : indexed.triangles) {
    const auto base = static_cast<std::int32_t>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(indexed.vertices[t[k]]);
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  DecimationOptions options;
  options.target_triangles = 500;
  const DecimationResult r = decimate(soup, options);
  EXPECT_EQ(r.welded_vertices, static_cast<std::int64_t>(soup.vertices.size() - indexed.vertices.size()));
  EXPECT_NEAR(static_cast<double>(r.triangles_after), 500.0, 10.0);
  EXPECT_TRUE(compute_mesh_metrics(r.mesh).closed);
}

TEST(Decimation, TargetLargerThanMeshNamesBothNumbers) {
  DecimationOptions options;
  options.target_triangles = 13;
  try {
    decimate(testing::cube_mesh(), options);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("13"), std::string::npos) << what;
    EXPECT_NE(what.find("12"), std::string::npos) << what;
  }
  EXPECT_THROW(decimate(TriMesh{}, {.target_triangles = 1}), InvalidInputError);
}

TEST(Decimation, OptionsNeedExactlyOneTarget) {
  DecimationOptions both;
  both.target_triangles = 10;
  both.reduction = 0.5;
  EXPECT_FALSE(both.validate().empty());
  EXPECT_FALSE(DecimationOptions{}.validate().empty());
  DecimationOptions bad;
  bad.reduction = 1.0;
  EXPECT_THROW(decimate(testing::cube_mesh(), bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
