// Quality tetrahedral meshing with TetGen: orientation, the radius-edge and dihedral statistics computed from the
// tetrahedra, volume conservation against the surface's enclosed volume, regions as element sets, and the
// refusals (open surface, self-intersection, seed outside); TetGen in a child process under a time limit, its
// mesh bit for bit the one it makes in this process.
#include "fem/tet_meshing.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"
#include "surface_fixtures.h"

namespace ivorybill::fem {
namespace {

namespace st = surface::testing;

// The axis-aligned box [lo, hi], 12 outward triangles.
TriMesh box_surface(const glm::dvec3& lo, const glm::dvec3& hi) {
  TriMesh m = st::cube_mesh(1.0);
  for (auto& v : m.vertices) v = lo + v * (hi - lo);
  return m;
}

// Divergence theorem over the triangles (outward CCW): the enclosed volume.
double enclosed_volume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += glm::dot(m.vertices[t[0]], glm::cross(m.vertices[t[1]], m.vertices[t[2]])) / 6.0;
  return v;
}

double set_volume(const FemModel& m, const ElementSet& s) {
  double v = 0.0;
  for (std::int32_t e : s.elements) v += signed_volume(m, static_cast<std::size_t>(e));
  return v;
}

void expect_quality_mesh(const TetMeshResult& r, double enclosed, const char* what) {
  const FemModel& m = r.model;
  ASSERT_FALSE(m.tets.empty()) << what;
  double total = 0.0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const double v = signed_volume(m, t);
    ASSERT_GT(v, 0.0) << what << " tet " << t;
    total += v;
  }
  EXPECT_NEAR(total, enclosed, 1e-9 * enclosed) << what;
  EXPECT_NEAR(r.quality.total_volume_mm3, enclosed, 1e-9 * enclosed) << what;
  EXPECT_LE(r.quality.worst_radius_edge, 2.0) << what;
  EXPECT_GT(r.quality.worst_min_dihedral_deg, 5.0) << what;
  EXPECT_EQ(r.quality.tetrahedra, static_cast<std::int64_t>(m.tets.size()));
  EXPECT_EQ(r.quality.nodes, static_cast<std::int64_t>(m.nodes.size()));
  const auto& h = r.quality.dihedral_histogram;
  ASSERT_EQ(h.size(), 18u);
  EXPECT_EQ(std::accumulate(h.begin(), h.end(), std::int64_t{0}), 6 * r.quality.tetrahedra);
  EXPECT_LE(r.quality.min_volume_mm3, r.quality.median_volume_mm3);
  EXPECT_LE(r.quality.median_volume_mm3, r.quality.max_volume_mm3);
  EXPECT_TRUE(m.materials.empty());
  EXPECT_TRUE(m.steps.empty());
  std::printf(
      "[ tet mesh ] %s: %lld tets, %lld nodes, worst radius-edge %.3f, worst min dihedral %.2f deg, "
      "%lld flipped, volume %.12g (surface %.12g), %.3f s\n",
      what, static_cast<long long>(r.quality.tetrahedra), static_cast<long long>(r.quality.nodes),
      r.quality.worst_radius_edge, r.quality.worst_min_dihedral_deg, static_cast<long long>(r.quality.flipped),
      r.quality.total_volume_mm3, enclosed, r.quality.seconds);
}

TEST(TetMeshing, IcosphereWithDefaultsIsPositiveAndOfQuality) {
  const TriMesh sphere = st::icosphere({{1.5, -2.0, 3.0}, 5.0}, 3);
  const TetMeshResult r = tetrahedralize_surface(sphere, {});
  EXPECT_EQ(r.switches, "pq1.4/10Q");
  expect_quality_mesh(r, enclosed_volume(sphere), "icosphere r=5 level 3");
  // No seeds: every tetrahedron is UNASSIGNED, and with a material the model validates.
  ASSERT_EQ(r.model.element_sets.size(), 1u);
  EXPECT_EQ(r.model.element_sets[0].name, "UNASSIGNED");
  EXPECT_EQ(r.model.element_sets[0].elements.size(), r.model.tets.size());
  FemModel m = r.model;
  m.materials = {{"SOFT", 0.1, 0.5, "[E] test"}};
  m.element_sets[0].material = "SOFT";
  EXPECT_NO_THROW(validate(m));
}

TEST(TetMeshing, BoxWithVolumeBoundRespectsIt) {
  const TriMesh box = box_surface({-1, 2, 0.5}, {3, 4, 3.5});  // 4 x 2 x 3 = 24 mm^3
  TetMeshOptions o;
  o.max_volume_mm3 = 0.05;
  const TetMeshResult r = tetrahedralize_surface(box, {}, o);
  EXPECT_EQ(r.switches, "pq1.4/10a0.05Q");
  expect_quality_mesh(r, 24.0, "box 4x2x3, a0.05");
  EXPECT_LE(r.quality.max_volume_mm3, 0.05 * (1 + 1e-9));
  EXPECT_GT(r.quality.tetrahedra, static_cast<std::int64_t>(24.0 / 0.05));
}

TEST(TetMeshing, TwoDisjointBoxesGiveTwoRegions) {
  const TriMesh two =
      st::concatenate(box_surface({0, 0, 0}, {2, 2, 2}), box_surface({5, 0, 0}, {8, 1, 1}));  // 8 and 3 mm^3
  std::vector<RegionSeed> seeds{{"CUBE", {1, 1, 1}, 0.0}, {"BAR", {6.5, 0.5, 0.5}, 0.02}};
  const TetMeshResult r = tetrahedralize_surface(two, seeds);
  EXPECT_EQ(r.switches, "pq1.4/10aAQ");
  expect_quality_mesh(r, 11.0, "two boxes");
  ASSERT_EQ(r.model.element_sets.size(), 2u);  // no UNASSIGNED
  EXPECT_EQ(r.model.element_sets[0].name, "CUBE");
  EXPECT_EQ(r.model.element_sets[1].name, "BAR");
  EXPECT_NEAR(set_volume(r.model, r.model.element_sets[0]), 8.0, 1e-9 * 8.0);
  EXPECT_NEAR(set_volume(r.model, r.model.element_sets[1]), 3.0, 1e-9 * 3.0);
  // The bar's own volume bound holds in the bar.
  for (std::int32_t e : r.model.element_sets[1].elements)
    EXPECT_LE(signed_volume(r.model, static_cast<std::size_t>(e)), 0.02 * (1 + 1e-9));
  for (std::size_t t = 0; t < r.model.tets.size(); ++t) {
    const glm::dvec3 c = (r.model.nodes[r.model.tets[t][0]] + r.model.nodes[r.model.tets[t][1]] +
                          r.model.nodes[r.model.tets[t][2]] + r.model.nodes[r.model.tets[t][3]]) /
                         4.0;
    EXPECT_EQ(r.region_of_tet[t], c.x < 3.5 ? 0 : 1) << "tet " << t;
  }

  // One seed only: the other box's tetrahedra are UNASSIGNED.
  const TetMeshResult one = tetrahedralize_surface(two, {{"BAR", {6.5, 0.5, 0.5}, 0.0}});
  ASSERT_EQ(one.model.element_sets.size(), 2u);
  EXPECT_EQ(one.model.element_sets[0].name, "BAR");
  EXPECT_EQ(one.model.element_sets[1].name, "UNASSIGNED");
  EXPECT_NEAR(set_volume(one.model, one.model.element_sets[0]), 3.0, 1e-9 * 3.0);
  EXPECT_NEAR(set_volume(one.model, one.model.element_sets[1]), 8.0, 1e-9 * 8.0);
}

TEST(TetMeshing, SelfIntersectingSurfaceIsRefusedInWords) {
  const TriMesh overlapping =
      st::concatenate(box_surface({0, 0, 0}, {2, 2, 2}), box_surface({1, 1.3, 0.7}, {3, 3.1, 2.6}));
  try {
    tetrahedralize_surface(overlapping, {});
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("intersects itself"), std::string::npos) << what;
    EXPECT_NE(what.find("pq1.4/10Q"), std::string::npos) << what;
  }
}

TEST(TetMeshing, OpenOrEmptySurfaceIsRefusedBeforeTetGen) {
  TriMesh open = box_surface({0, 0, 0}, {1, 1, 1});
  open.triangles.pop_back();
  try {
    tetrahedralize_surface(open, {});
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not closed"), std::string::npos) << what;
    EXPECT_NE(what.find("3 of its 18 edges"), std::string::npos) << what;
  }
  EXPECT_THROW(tetrahedralize_surface(TriMesh{}, {}), InvalidInputError);
  TriMesh bad_index = box_surface({0, 0, 0}, {1, 1, 1});
  bad_index.triangles[0][1] = 99;
  EXPECT_THROW(tetrahedralize_surface(bad_index, {}), InvalidInputError);
}

TEST(TetMeshing, SeedOutsideAndBadOptionsAreRefused) {
  const TriMesh box = box_surface({0, 0, 0}, {1, 1, 1});
  EXPECT_THROW(tetrahedralize_surface(box, {{"OUT", {2, 0.5, 0.5}, 0.0}}), InvalidInputError);
  EXPECT_THROW(tetrahedralize_surface(box, {{"UNASSIGNED", {0.5, 0.5, 0.5}, 0.0}}), ConfigError);
  TetMeshOptions o;
  o.max_radius_edge = 0.9;
  EXPECT_THROW(tetrahedralize_surface(box, {}, o), ConfigError);
  o = {};
  o.min_dihedral_deg = 75.0;
  EXPECT_THROW(tetrahedralize_surface(box, {}, o), ConfigError);
  o = {};
  o.max_volume_mm3 = -1.0;
  EXPECT_THROW(tetrahedralize_surface(box, {}, o), ConfigError);
  // -Y: the surface's triangles stay as they are, the boundary gets no new points (and TetGen then adds only
  // the interior points that encroach on no boundary triangle, so a volume bound may stay unmet).
  const TriMesh sphere = st::icosphere({{0, 0, 0}, 5.0}, 2);
  o = {};
  o.no_boundary_steiner = true;
  o.max_volume_mm3 = 1.0;
  const TetMeshResult r = tetrahedralize_surface(sphere, {}, o);
  EXPECT_EQ(r.switches, "pq1.4/10a1YQ");
  EXPECT_NEAR(r.quality.total_volume_mm3, enclosed_volume(sphere), 1e-9 * enclosed_volume(sphere));
  std::size_t on_boundary = 0;
  for (const glm::dvec3& p : r.model.nodes) on_boundary += std::abs(glm::length(p) - 5.0) < 1e-9 ? 1 : 0;
  EXPECT_EQ(on_boundary, sphere.vertex_count());
  EXPECT_GT(r.model.nodes.size(), sphere.vertex_count());
  std::printf(
      "[ tet mesh ] icosphere -Y a1: %lld tets, %lld nodes, largest volume %.3f mm^3, worst radius-edge %.3f, "
      "worst min dihedral %.2f deg\n",
      static_cast<long long>(r.quality.tetrahedra), static_cast<long long>(r.quality.nodes), r.quality.max_volume_mm3,
      r.quality.worst_radius_edge, r.quality.worst_min_dihedral_deg);
}

void expect_same_mesh(const TetMeshResult& a, const TetMeshResult& b, const char* what) {
  ASSERT_EQ(a.model.nodes.size(), b.model.nodes.size()) << what;
  ASSERT_EQ(a.model.tets.size(), b.model.tets.size()) << what;
  std::size_t differing_nodes = 0, differing_tets = 0;
  for (std::size_t i = 0; i < a.model.nodes.size(); ++i)
    for (int k = 0; k < 3; ++k) differing_nodes += a.model.nodes[i][k] != b.model.nodes[i][k];  // bit for bit
  for (std::size_t t = 0; t < a.model.tets.size(); ++t) differing_tets += a.model.tets[t] != b.model.tets[t];
  EXPECT_EQ(differing_nodes, 0u) << what;
  EXPECT_EQ(differing_tets, 0u) << what;
  EXPECT_EQ(a.region_of_tet, b.region_of_tet) << what;
  ASSERT_EQ(a.model.element_sets.size(), b.model.element_sets.size()) << what;
  for (std::size_t s = 0; s < a.model.element_sets.size(); ++s) {
    EXPECT_EQ(a.model.element_sets[s].name, b.model.element_sets[s].name) << what;
    EXPECT_EQ(a.model.element_sets[s].elements, b.model.element_sets[s].elements) << what;
  }
  EXPECT_EQ(a.quality.flipped, b.quality.flipped) << what;
  EXPECT_EQ(a.quality.worst_radius_edge, b.quality.worst_radius_edge) << what;
  EXPECT_EQ(a.quality.dihedral_histogram, b.quality.dihedral_histogram) << what;
  EXPECT_EQ(a.switches, b.switches) << what;
}

TEST(TetMeshing, ChildProcessMeshIsTheInProcessMeshBitForBit) {
  TetMeshOptions here;
  here.run_in_child_process = false;
  const TetMeshOptions child;  // the default
  ASSERT_TRUE(child.run_in_child_process);

  // Regions with their own volume bounds (tetrahedron attributes come back from the child too).
  const TriMesh two = st::concatenate(box_surface({0, 0, 0}, {2, 2, 2}), box_surface({5, 0, 0}, {8, 1, 1}));
  const std::vector<RegionSeed> seeds{{"CUBE", {1, 1, 1}, 0.0}, {"BAR", {6.5, 0.5, 0.5}, 0.02}};
  const TetMeshResult boxes_child = tetrahedralize_surface(two, seeds, child);
  const TetMeshResult boxes_here = tetrahedralize_surface(two, seeds, here);
  expect_same_mesh(boxes_child, boxes_here, "two boxes");
  EXPECT_EQ(boxes_child.model.tets.size(), 478u);

  // A refined sphere with a global volume bound: thousands of Steiner points.
  const TriMesh sphere = st::icosphere({{1.5, -2.0, 3.0}, 5.0}, 3);
  TetMeshOptions bounded_child = child, bounded_here = here;
  bounded_child.max_volume_mm3 = bounded_here.max_volume_mm3 = 0.2;
  const TetMeshResult sphere_child = tetrahedralize_surface(sphere, {}, bounded_child);
  const TetMeshResult sphere_here = tetrahedralize_surface(sphere, {}, bounded_here);
  expect_same_mesh(sphere_child, sphere_here, "icosphere a0.2");
  EXPECT_GT(sphere_child.model.tets.size(), 2600u);  // 519 mm^3 at most 0.2 mm^3 a tetrahedron
  std::printf("[ tet mesh ] child process and in-process: %zu and %zu tets, identical; TetGen %.3f s against %.3f s\n",
              boxes_child.model.tets.size(), sphere_child.model.tets.size(), sphere_child.quality.tetgen_seconds,
              sphere_here.quality.tetgen_seconds);
}

TEST(TetMeshing, TimeLimitStopsTetGen) {
  // 5120 triangles and a 0.05 mm^3 bound: about 600 000 tetrahedra, several seconds of TetGen.
  const TriMesh sphere = st::icosphere({{0, 0, 0}, 10.0}, 4);
  TetMeshOptions o;
  o.max_volume_mm3 = 0.05;
  o.time_limit_s = 0.05;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    tetrahedralize_surface(sphere, {}, o);
    FAIL() << "expected ResourceError";
  } catch (const ResourceError& e) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string what = e.what();
    EXPECT_NE(what.find("did not finish within 0.05 s"), std::string::npos) << what;
    EXPECT_NE(what.find("pq1.4/10a0.05Q"), std::string::npos) << what;
    EXPECT_NE(what.find("5120 surface triangles"), std::string::npos) << what;
    EXPECT_NE(what.find("max_radius_edge"), std::string::npos) << what;
    EXPECT_NE(what.find("min_dihedral_deg"), std::string::npos) << what;
    EXPECT_LT(s, 0.05 + 2.0) << what;
    std::printf("[ tet mesh ] time limit 0.05 s: stopped after %.3f s\n", s);
  }
}

TEST(TetMeshing, TimeLimitMustBePositive) {
  const TriMesh box = box_surface({0, 0, 0}, {1, 1, 1});
  for (double limit : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    TetMeshOptions o;
    o.time_limit_s = limit;
    try {
      tetrahedralize_surface(box, {}, o);
      FAIL() << "expected ConfigError for time_limit_s = " << limit;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("time_limit_s"), std::string::npos) << e.what();
    }
  }
}

TEST(TetMeshing, FiftyThousandTetSphereTime) {
  const TriMesh sphere = st::icosphere({{0, 0, 0}, 10.0}, 4);
  TetMeshOptions o;
  o.max_volume_mm3 = 0.5;
  const TetMeshResult r = tetrahedralize_surface(sphere, {}, o);
  expect_quality_mesh(r, enclosed_volume(sphere), "sphere r=10 level 4, a0.5");
  EXPECT_GT(r.quality.tetrahedra, 40000);
  EXPECT_LT(r.quality.tetrahedra, 70000);
  EXPECT_LT(r.quality.seconds, ivorybill::testing::time_limit(5.0));
  std::printf("[ tet mesh ] %lld tets in %.3f s (TetGen %.3f s); target <= 5 s\n",
              static_cast<long long>(r.quality.tetrahedra), r.quality.seconds, r.quality.tetgen_seconds);
}

}  // namespace
}  // namespace ivorybill::fem
