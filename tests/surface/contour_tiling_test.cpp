// Contour tiling on shapes built in code with known answers: a sphere (also on anisotropic and reflected
// grids), a torus (holes on the slices, genus 1), a "Y" that branches, an arch whose two legs merge, a cone
// whose tip needs a cap and a closed tube with a cavity. Each must be closed, manifold and outward, with its
// volume and area close to the analytic value (or to flying edges' on the same field).
#include <algorithm>
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/contour_tiling.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface/surface_distance.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

using testing::pi;
using Sdf = std::function<double(const glm::dvec3&)>;

// HU = 1000 tanh(-sdf / 3 mm), as surface_fixtures.h: the isovalue 0 HU lies on the true surface.
Volume sdf_volume(const ImageGeometry& g, const Sdf& sdf) {
  Volume v;
  v.geometry = g;
  v.voxels.resize(static_cast<std::size_t>(g.voxel_count()));
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        v.at(i, j, k) = static_cast<std::int16_t>(std::lround(1000.0 * std::tanh(-sdf(g.index_to_physical(glm::dvec3(i, j, k))) / 3.0)));
  return v;
}

ImageGeometry grid(glm::dvec3 spacing, double half_extent_mm) {
  ImageGeometry g;
  g.spacing = spacing;
  for (int a = 0; a < 3; ++a) g.dims[a] = static_cast<std::int64_t>(std::ceil(2 * half_extent_mm / spacing[a])) + 1;
  g.origin = -0.5 * spacing * glm::dvec3(g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1) + glm::dvec3(0.13, -0.21, 0.07);
  return g;
}

double capsule(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, double r) {
  const glm::dvec3 ab = b - a;
  const double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab)) - r;
}

void expect_closed_manifold(const MeshMetrics& m) {
  EXPECT_TRUE(m.closed) << m.boundary_edges << " boundary edges";
  EXPECT_TRUE(m.edge_manifold) << m.non_manifold_edges << " non-manifold edges";
  EXPECT_TRUE(m.vertex_manifold) << m.non_manifold_vertices << " non-manifold vertices";
  EXPECT_TRUE(m.consistently_oriented);
  EXPECT_EQ(m.degenerate_triangles, 0);
}

TEST(ContourTiling, SphereVolumeAreaAndDistance) {
  const testing::Sphere s = testing::unit_test_sphere();
  const Volume v = testing::sphere_volume(testing::sphere_geometry(), {s});
  const ContourTilingResult r = contour_tiling(v, 0.0);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_EQ(m.components, 1);
  const double vol = 4.0 / 3.0 * pi * std::pow(s.radius, 3), area = 4 * pi * s.radius * s.radius;
  EXPECT_NEAR(m.enclosed_volume_mm3, vol, 0.01 * vol);
  EXPECT_NEAR(m.area_mm2, area, 0.02 * area);
  EXPECT_EQ(r.branchings, 0);
  EXPECT_EQ(r.caps, 2);  // the two poles
  const auto d = distance_to_sdf(r.mesh, [&](const glm::dvec3& p) { return testing::spheres_sdf({s}, p); }, 1.0);
  EXPECT_LT(d.p95_mm, 0.25);
  const TriMesh fe = extract_isosurface(v, {});
  EXPECT_GT(static_cast<double>(r.mesh.triangle_count()), 0.5 * static_cast<double>(fe.triangle_count()));
  EXPECT_LT(static_cast<double>(r.mesh.triangle_count()), 1.5 * static_cast<double>(fe.triangle_count()));
}

TEST(ContourTiling, AnisotropicAndReflectedGridStaysOutward) {
  const testing::Sphere s{{0.4, -0.3, 0.2}, 15.0};
  for (bool reflect : {false, true}) {
    ImageGeometry g = grid({0.8, 1.1, 2.5}, 19.0);
    if (reflect) {  // i runs towards -x: left-handed index frame over the same box
      g.direction = glm::dmat3(glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1));
      g.origin.x = -g.origin.x;
    }
    const Volume v = sdf_volume(g, [&](const glm::dvec3& p) { return testing::spheres_sdf({s}, p); });
    const MeshMetrics m = compute_mesh_metrics(contour_tiling_surface(v, 0.0));
    expect_closed_manifold(m);
    const double vol = 4.0 / 3.0 * pi * std::pow(s.radius, 3);
    EXPECT_NEAR(m.enclosed_volume_mm3, vol, 0.02 * vol) << "reflect " << reflect;  // positive: outward
  }
}

TEST(ContourTiling, TorusHasHolesAndGenusOne) {
  const double big = 14.0, small = 5.0;
  const Sdf sdf = [&](const glm::dvec3& p) { return std::hypot(std::hypot(p.x, p.y) - big, p.z) - small; };
  const Volume v = sdf_volume(grid({1, 1, 1}, 21), sdf);
  const ContourTilingResult r = contour_tiling(v, 0.0);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  EXPECT_EQ(m.euler_characteristic, 0);
  EXPECT_GT(r.holes, 0);
  const double vol = 2 * pi * pi * big * small * small, area = 4 * pi * pi * big * small;
  EXPECT_NEAR(m.enclosed_volume_mm3, vol, 0.02 * vol);
  EXPECT_NEAR(m.area_mm2, area, 0.03 * area);
}

// Compares with flying edges on the same field, whose volume is within ~0.5 % of the truth on these shapes.
void expect_like_isosurface(const Volume& v, const MeshMetrics& m, double tolerance) {
  const MeshMetrics fe = compute_mesh_metrics(extract_isosurface(v, {}));
  EXPECT_NEAR(m.enclosed_volume_mm3, fe.enclosed_volume_mm3, tolerance * fe.enclosed_volume_mm3);
  EXPECT_NEAR(m.area_mm2, fe.area_mm2, 2 * tolerance * fe.area_mm2);
}

TEST(ContourTiling, YBranches) {
  const glm::dvec3 fork{0, 0, 2};
  const Sdf sdf = [&](const glm::dvec3& p) {
    return std::min({capsule(p, {0, 0, -16}, fork, 5), capsule(p, fork, {-11, 0, 15}, 4), capsule(p, fork, {11, 0, 15}, 4)});
  };
  const Volume v = sdf_volume(grid({1, 1, 1.5}, 23), sdf);
  const ContourTilingResult r = contour_tiling(v, 0.0);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_GE(r.branchings, 1);
  EXPECT_GE(r.bridges, 1);
  EXPECT_EQ(r.caps, 3);
  expect_like_isosurface(v, m, 0.02);
  const auto d = distance_to_sdf(r.mesh, sdf, 1.0);
  EXPECT_LT(d.p95_mm, 0.75);
}

TEST(ContourTiling, ArchLegsMerge) {
  const Sdf sdf = [&](const glm::dvec3& p) {
    return std::min({capsule(p, {-10, 0, -15}, {-10, 0, 8}, 4), capsule(p, {10, 0, -15}, {10, 0, 8}, 4),
                     capsule(p, {-10, 0, 8}, {10, 0, 8}, 5)});
  };
  const Volume v = sdf_volume(grid({1, 1, 1}, 21), sdf);
  const ContourTilingResult r = contour_tiling(v, 0.0);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_GE(r.branchings, 1);
  expect_like_isosurface(v, m, 0.02);
}

TEST(ContourTiling, ConeTipIsCapped) {
  // Cone along +z, apex at z = 12, base radius 10 at z = -10, flat base.
  const Sdf sdf = [&](const glm::dvec3& p) {
    const double h = 22.0, rb = 10.0;
    const double q = std::hypot(p.x, p.y), side = (q - rb * (12.0 - p.z) / h) * h / std::hypot(h, rb);
    return std::max(side, -10.0 - p.z);
  };
  const Volume v = sdf_volume(grid({1, 1, 1}, 15), sdf);
  const ContourTilingResult r = contour_tiling(v, 0.0);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_EQ(r.caps, 2);
  const double vol = pi * 10 * 10 * 22 / 3.0;
  EXPECT_NEAR(m.enclosed_volume_mm3, vol, 0.03 * vol);
}

TEST(ContourTiling, ClosedTubeKeepsItsCavity) {
  // A capsule shell: outer radius 10, wall 3 mm; the cavity is a second, inward-facing surface.
  const Sdf sdf = [&](const glm::dvec3& p) {
    const double d = capsule(p, {0, 0, -8}, {0, 0, 8}, 10);
    return std::max(d, -(d + 3.0));
  };
  const Volume v = sdf_volume(grid({1, 1, 1.25}, 21), sdf);
  const ContourTilingResult r = contour_tiling(v, 0.0);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  EXPECT_EQ(m.components, 2);
  EXPECT_EQ(m.euler_characteristic, 4);
  EXPECT_GT(r.holes, 0);
  auto capsule_volume = [](double rad, double len) { return pi * rad * rad * len + 4.0 / 3.0 * pi * rad * rad * rad; };
  const double vol = capsule_volume(10, 16) - capsule_volume(7, 16);
  EXPECT_NEAR(m.enclosed_volume_mm3, vol, 0.03 * vol);
}

// Random unions of tilted capsules (seeded): merging, splitting and many-to-many groups, small pieces
// living on one slice, nested shapes. Every one must come out closed, manifold and outward with the volume
// of flying edges on the same field.
TEST(ContourTiling, RandomCapsuleUnionsStayClosedAndManifold) {
  std::uint64_t state = 12345;
  auto uniform = [&](double a, double b) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return a + (b - a) * static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<std::array<glm::dvec3, 2>> ends;
    std::vector<double> radii;
    const int count = 3 + trial % 5;
    for (int c = 0; c < count; ++c) {
      ends.push_back({glm::dvec3(uniform(-14, 14), uniform(-14, 14), uniform(-14, 14)),
                      glm::dvec3(uniform(-14, 14), uniform(-14, 14), uniform(-14, 14))});
      radii.push_back(uniform(1.2, 5.0));
    }
    const Sdf sdf = [&](const glm::dvec3& p) {
      double d = 1e30;
      for (std::size_t c = 0; c < ends.size(); ++c) d = std::min(d, capsule(p, ends[c][0], ends[c][1], radii[c]));
      return d;
    };
    const Volume v = sdf_volume(grid({1, 1, 1.0 + 0.25 * (trial % 4)}, 21), sdf);
    const ContourTilingResult r = contour_tiling(v, 0.0);
    const MeshMetrics m = compute_mesh_metrics(r.mesh);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ", " << r.to_json().dump());
    expect_closed_manifold(m);
    const MeshMetrics fe = compute_mesh_metrics(extract_isosurface(v, {}));
    EXPECT_NEAR(m.enclosed_volume_mm3, fe.enclosed_volume_mm3, 0.03 * fe.enclosed_volume_mm3);
  }
}

TEST(ContourTiling, SmoothingKeepsTheSurfaceClosedAndItsVolume) {
  const testing::Sphere s = testing::unit_test_sphere();
  const Volume v = testing::sphere_volume(testing::sphere_geometry(), {s});
  ContourTilingOptions o;
  o.smooth = true;
  const ContourTilingResult r = contour_tiling(v, 0.0, o);
  const MeshMetrics m = compute_mesh_metrics(r.mesh);
  expect_closed_manifold(m);
  const double vol = 4.0 / 3.0 * pi * std::pow(s.radius, 3);
  EXPECT_NEAR(m.enclosed_volume_mm3, vol, 0.01 * vol);
  const auto d = distance_to_sdf(r.mesh, [&](const glm::dvec3& p) { return testing::spheres_sdf({s}, p); }, 1.0);
  EXPECT_LT(d.p95_mm, 0.25);
}

TEST(ContourTiling, BandedProgrammeMatchesFullProgramme) {
  const testing::Sphere s = testing::unit_test_sphere();
  const Volume v = testing::sphere_volume(testing::sphere_geometry(), {s});
  ContourTilingOptions full, banded;
  full.full_programme_max_cells = std::int64_t{1} << 40;
  banded.full_programme_max_cells = 0;
  const double a_full = mesh_area_mm2(contour_tiling_surface(v, 0.0, full));
  const double a_band = mesh_area_mm2(contour_tiling_surface(v, 0.0, banded));
  EXPECT_GE(a_band, a_full - 1e-6);           // the full programme is the minimum
  EXPECT_NEAR(a_band, a_full, 2e-4 * a_full);  // and the band finds it (nearly)
}

TEST(ContourTiling, TooManyContoursNamesSliceAndOption) {
  ImageGeometry g;
  g.dims = {40, 40, 3};
  Volume v;
  v.geometry = g;
  v.voxels.assign(static_cast<std::size_t>(g.voxel_count()), -1000);
  for (std::int64_t j = 0; j < 40; j += 2)
    for (std::int64_t i = 0; i < 40; i += 2) v.at(i, j, 1) = 1000;  // 400 separate specks on slice 1
  ContourTilingOptions o;
  o.max_contours_per_slice = 100;
  try {
    contour_tiling(v, 0.0, o);
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("k = 1"), std::string::npos) << what;
    EXPECT_NE(what.find("max_contours_per_slice"), std::string::npos) << what;
  }
  o.max_contours_per_slice = 400;
  EXPECT_TRUE(compute_mesh_metrics(contour_tiling_surface(v, 0.0, o)).closed);
}

TEST(ContourTiling, ReportsProgressAndHonoursCancellation) {
  const Volume v = testing::sphere_volume(testing::sphere_geometry(), {testing::unit_test_sphere()});
  std::vector<double> seen;
  contour_tiling(v, 0.0, {}, [&](std::string_view, double f) {
    seen.push_back(f);
    return true;
  });
  ASSERT_GE(seen.size(), 2u);
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_THROW(contour_tiling(v, 0.0, {}, [](std::string_view, double f) { return f < 0.5; }), CancelledError);
}

TEST(ContourTiling, BadOptionsAndEmptyField) {
  ContourTilingOptions o;
  o.band_vertices = 0;
  EXPECT_FALSE(o.validate().empty());
  const Volume v = testing::sphere_volume(testing::sphere_geometry(), {testing::unit_test_sphere()});
  EXPECT_THROW(contour_tiling(v, 0.0, o), ConfigError);
  EXPECT_THROW(contour_tiling(v, 5000.0), InvalidInputError);  // selects nothing
}

}  // namespace
}  // namespace ivorybill::surface
