// Repair to an animation mesh on tiny meshes built in code, each with one known defect.
#include "surface/mesh_repair.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/mesh_metrics.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

void expect_valid(const RepairReport& r) {
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.self_intersection_free);
  EXPECT_TRUE(r.valid()) << r.problems();
}

TEST(MeshRepair, CleanCubeIsUnchanged) {
  const RepairResult r = repair_mesh(testing::cube_mesh(2.0));
  expect_valid(r.report);
  EXPECT_EQ(r.report.faces_reoriented, 0);
  EXPECT_EQ(r.report.holes_filled, 0);
  EXPECT_EQ(r.report.merged_vertices, 0);
  EXPECT_EQ(r.mesh.triangle_count(), 12u);
  EXPECT_NEAR(mesh_signed_volume_mm3(r.mesh), 8.0, 1e-12);
}

TEST(MeshRepair, FlippedFaceIsReoriented) {
  TriMesh m = testing::cube_mesh(2.0);
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  ASSERT_FALSE(compute_mesh_metrics(m).consistently_oriented);
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_EQ(r.report.faces_reoriented, 1);
  EXPECT_NEAR(mesh_signed_volume_mm3(r.mesh), 8.0, 1e-12);
}

TEST(MeshRepair, InsideOutSphereIsTurnedOutward) {
  const RepairResult r = repair_mesh(testing::flipped(testing::icosphere({{0, 0, 0}, 5.0}, 2)));
  expect_valid(r.report);
  EXPECT_EQ(r.report.components_reversed, 1);
  EXPECT_GT(mesh_signed_volume_mm3(r.mesh), 0.9 * 4.0 / 3.0 * M_PI * 125.0);
}

TEST(MeshRepair, HoleIsFilled) {
  TriMesh m = testing::icosphere({{0, 0, 0}, 5.0}, 3);
  m.triangles.erase(m.triangles.begin() + 10);
  m.triangles.erase(m.triangles.begin() + 10);  // two neighbours gone: one hole of 4 border edges (or two)
  ASSERT_FALSE(compute_mesh_metrics(m).closed);
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_GE(r.report.holes_filled, 1);
  EXPECT_EQ(r.report.hole_triangles_added, 2);
  EXPECT_EQ(r.mesh.triangle_count(), testing::icosphere({{0, 0, 0}, 5.0}, 3).triangle_count());
}

TEST(MeshRepair, LargeHoleCanBeLeftOpenAndThenRefuses) {
  TriMesh m = testing::icosphere({{0, 0, 0}, 5.0}, 3);
  m.triangles.resize(m.triangles.size() - 40);
  RepairOptions o;
  o.max_hole_edges = 4;
  o.require_valid = false;
  const RepairResult r = repair_mesh(m, o);
  EXPECT_FALSE(r.report.closed);
  EXPECT_GE(r.report.holes_left_open, 1);
  o.require_valid = true;
  try {
    (void)repair_mesh(m, o);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos) << e.what();
  }
}

TEST(MeshRepair, DuplicatedSeamIsWelded) {
  // A cube as a triangle soup: every triangle has its own three vertices (an STL read without merging).
  const TriMesh cube = testing::cube_mesh(2.0);
  TriMesh soup;
  for (const auto& t : cube.triangles) {
    const auto n = static_cast<std::int32_t>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(cube.vertices[t[k]]);
    soup.triangles.push_back({n, n + 1, n + 2});
  }
  const RepairResult r = repair_mesh(soup);
  expect_valid(r.report);
  EXPECT_EQ(r.report.merged_vertices + r.report.borders_stitched > 0, true);
  EXPECT_EQ(r.mesh.vertex_count(), 8u);
  EXPECT_NEAR(mesh_signed_volume_mm3(r.mesh), 8.0, 1e-12);
}

TEST(MeshRepair, DegenerateTrianglesAreRemoved) {
  TriMesh m = testing::cube_mesh(2.0);
  m.triangles.push_back({0, 0, 1});       // repeated index
  m.triangles.push_back(m.triangles[0]);  // duplicated triangle
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_EQ(r.report.degenerate_triangles_removed, 2);
  EXPECT_EQ(r.mesh.triangle_count(), 12u);
}

TEST(MeshRepair, NonManifoldVertexIsSplit) {
  // Two tetrahedra touching at one vertex (a pinch point): closed, but the vertex has two fans.
  TriMesh a = testing::tetrahedron_mesh(1.0);
  TriMesh b = a;
  for (auto& p : b.vertices) p = -p;  // point reflection through the origin turns it inside out...
  b = testing::flipped(b);            // ...so flip it back
  TriMesh m = testing::concatenate(a, b);
  for (auto& t : m.triangles)
    for (auto& i : t)
      if (i == 4) i = 0;  // share vertex 0 (origin)
  ASSERT_FALSE(compute_mesh_metrics(m).vertex_manifold);
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_EQ(r.report.non_manifold_vertices_split, 1);
  EXPECT_EQ(r.report.pinch_vertices_separated, 2);
  EXPECT_EQ(r.report.self_intersecting_pairs_before, 0);
  // The two copies are apart, but by little: 1 % of the way to their one-ring centroids (~0.005 here).
  EXPECT_NEAR(mesh_signed_volume_mm3(r.mesh), 2.0 / 6.0, 0.01);
  EXPECT_EQ(r.mesh.triangle_count(), 8u);
}

TEST(MeshRepair, IntersectingSpheresBecomeTheirUnion) {
  const TriMesh a = testing::icosphere({{0, 0, 0}, 5.0}, 3), b = testing::icosphere({{6, 0.3, 0.2}, 5.0}, 3);
  const TriMesh m = testing::concatenate(a, b);
  ASSERT_GT(count_self_intersections(m), 0);
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_GT(r.report.self_intersecting_pairs_before, 0);
  EXPECT_EQ(r.report.self_intersecting_pairs_after, 0);
  EXPECT_EQ(count_self_intersections(r.mesh), 0);
  // Union of two balls of radius R at distance d: 2 V_ball - lens, lens = pi (4R + d)(2R - d)^2 / 12.
  const double R = 5.0, d = std::sqrt(36.0 + 0.09 + 0.04);
  const double ball = mesh_signed_volume_mm3(a);  // the polyhedral ball, slightly under 4/3 pi R^3
  const double lens = M_PI * (4 * R + d) * std::pow(2 * R - d, 2) / 12.0 * ball / (4.0 / 3.0 * M_PI * R * R * R);
  EXPECT_NEAR(mesh_signed_volume_mm3(r.mesh), 2 * ball - lens, 0.01 * (2 * ball - lens));
  EXPECT_EQ(compute_mesh_metrics(r.mesh).components, 1);
  EXPECT_EQ(r.report.components_merged, 1);  // two balls, one solid
  EXPECT_EQ(r.report.groups_topology_changed, 0);
}

// A large body with a local fold (one vertex pushed past its neighbour, as decimation leaves them) and small
// fragments: two balls half through the skin and two overlapping balls apart from it. CGAL 5.5's autorefine
// kept the fragments and dropped the body (113 cm^3 -> 10 mm^3), the failure seen on a decimated bird skin.
TriMesh folded_body_with_fragments(double* body_volume) {
  TriMesh body = testing::icosphere({{0, 0, 0}, 30.0}, 4);
  std::int32_t w = -1;
  for (const auto& t : body.triangles)
    for (int j = 0; j < 3; ++j)
      if (t[j] == 0) w = t[(j + 1) % 3];
  const glm::dvec3 v = body.vertices[0], q = body.vertices[w];
  body.vertices[0] = q + 1.2 * (q - v);
  *body_volume = mesh_signed_volume_mm3(body);
  TriMesh m = body;
  for (const testing::Sphere& s : {testing::Sphere{{0, 0, -30.5}, 1.0}, testing::Sphere{{0, 31.5, 0}, 1.0},
                                   testing::Sphere{{40, 0, 0}, 1.0}, testing::Sphere{{40.8, 0.2, 0.1}, 1.0}})
    m = testing::concatenate(m, testing::icosphere(s, 1));
  return m;
}

TEST(MeshRepair, LocalFoldDoesNotLoseTheBody) {
  double body_volume = 0.0;
  const TriMesh m = folded_body_with_fragments(&body_volume);
  ASSERT_GT(count_self_intersections(m), 0);
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_EQ(count_self_intersections(r.mesh), 0);
  EXPECT_GT(r.report.self_intersecting_pairs_before, 0);
  // The body plus at most the fragments' few mm^3 (a ball of radius 1 at level 1: < 4.2 mm^3 each).
  EXPECT_NEAR(r.report.volume_after_mm3, body_volume, 0.005 * body_volume);
  EXPECT_GT(static_cast<double>(r.mesh.vertex_count()), 0.95 * static_cast<double>(m.vertex_count()));
  EXPECT_NEAR(mesh_area_mm2(r.mesh), mesh_area_mm2(m), 0.02 * mesh_area_mm2(m));
}

// A ring of square cross-section (genus 1, R = 10 mm, half-width 2 mm, 48 segments) whose one short neck
// segment (half-width 0.25 mm, 1.3 mm long) is twisted by a quarter turn and distorted, so that the four
// sides of the neck cross each other: the one-voxel bridge closing a thin ring of bone on the sample
// skeleton after smoothing (20 crossing face pairs there). CGAL's genus-preserving local repair cannot make
// a disk around the annular neck that is free of intersections (on the sample it gave up; here it replaces a
// large patch and loses 2.2 % of the volume); cutting the neck and capping its ends costs < 0.01 %.
TriMesh ring_with_crossed_neck(bool crossed) {
  const int n = 48;
  const double R = 10.0, half_width = 2.0, neck = 0.25;
  const double distortion[4] = {0.3, 0.9, -0.3, 0.5};  // radians added to the corner angles of ring 1
  TriMesh m;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * M_PI * i / n;
    const glm::dvec3 c(R * std::cos(t), R * std::sin(t), 0.0), er(std::cos(t), std::sin(t), 0.0), ez(0, 0, 1);
    const double h = (i == 0 || i == 1) ? neck : half_width;
    for (int k = 0; k < 4; ++k) {
      const double p = M_PI / 4 + k * M_PI / 2 + (crossed && i == 1 ? distortion[k] : 0.0);
      m.vertices.push_back(c + h * std::sqrt(2.0) * (std::cos(p) * er + std::sin(p) * ez));
    }
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const int shift = (crossed && i == 0) ? 1 : 0;  // corner k of ring 0 joins corner k + 1 of ring 1
    for (int k = 0; k < 4; ++k) {
      const std::int32_t a0 = 4 * i + k, a1 = 4 * i + (k + 1) % 4;
      const std::int32_t b0 = 4 * j + (k + shift) % 4, b1 = 4 * j + (k + 1 + shift) % 4;
      m.triangles.push_back({a0, b1, a1});
      m.triangles.push_back({a0, b0, b1});
    }
  }
  if (mesh_signed_volume_mm3(m) < 0.0) m = testing::flipped(m);
  return m;
}

TEST(MeshRepair, CrossedBridgeOfARingIsCutAndCapped) {
  const TriMesh plain = ring_with_crossed_neck(false);
  ASSERT_EQ(count_self_intersections(plain), 0);
  ASSERT_EQ(compute_mesh_metrics(plain).euler_characteristic, 0);
  const TriMesh m = ring_with_crossed_neck(true);
  const MeshMetrics before = compute_mesh_metrics(m);
  ASSERT_TRUE(before.closed && before.edge_manifold && before.consistently_oriented);
  ASSERT_GT(count_self_intersections(m), 0);
  const RepairResult r = repair_mesh(m);
  expect_valid(r.report);
  EXPECT_EQ(count_self_intersections(r.mesh), 0);
  EXPECT_EQ(r.report.self_intersecting_groups, 1);
  EXPECT_EQ(r.report.groups_topology_changed, 1);
  EXPECT_EQ(r.report.components_merged, 0);
  // The neck holds 0.16 mm^3 of the ring's 956 mm^3; the genus-kept patch lost 21 mm^3.
  EXPECT_NEAR(r.report.volume_after_mm3, before.enclosed_volume_mm3, 0.002 * before.enclosed_volume_mm3);
  const MeshMetrics after = compute_mesh_metrics(r.mesh);
  EXPECT_EQ(after.components, 1);
  EXPECT_EQ(after.euler_characteristic, 2);  // the handle is cut: a C-shaped solid
  EXPECT_NEAR(after.area_mm2, before.area_mm2, 0.01 * before.area_mm2);
}

TEST(MeshRepair, LossGuardNamesTheStep) {
  // Every triangle of a cube twice, with its own vertices: welding and duplicate removal keep one half of
  // the area, which is legitimate but more than a guard of 40 % lets pass.
  const TriMesh cube = testing::cube_mesh(2.0);
  TriMesh m = testing::concatenate(cube, cube);
  RepairOptions o;
  EXPECT_NEAR(mesh_signed_volume_mm3(repair_mesh(m, o).mesh), 8.0, 1e-9);  // 50 %: the default lets it pass
  o.max_lost_fraction = 0.4;
  try {
    (void)repair_mesh(m, o);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("step 'soup to mesh' lost 50.0 % of the area"), std::string::npos) << what;
    EXPECT_NE(what.find("max_lost_fraction = 0.4"), std::string::npos) << what;
  }
  o.max_lost_fraction = 0.0;
  EXPECT_THROW(repair_mesh(cube, o), ConfigError);
}

TEST(MeshRepair, EmptyAndBadIndices) {
  EXPECT_THROW(repair_mesh(TriMesh{}), InvalidInputError);
  TriMesh m = testing::cube_mesh();
  m.triangles[0][0] = 99;
  // Refused before anything reads vertex 99 (the volume was measured first: a heap overflow under ASan).
  try {
    repair_mesh(m);
    ADD_FAILURE() << "a vertex index beyond the mesh was repaired";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 0 has vertex index 99 (the mesh has 8 vertices)"), std::string::npos)
        << e.what();
  }
  RepairOptions o;
  o.max_hole_edges = -1;
  EXPECT_THROW(repair_mesh(testing::cube_mesh(), o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
