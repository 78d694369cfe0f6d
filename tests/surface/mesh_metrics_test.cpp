#include "surface/mesh_metrics.h"

#include <gtest/gtest.h>

#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

TEST(MeshMetrics, CubeExact) {
  const MeshMetrics m = compute_mesh_metrics(testing::cube_mesh(2.0));
  EXPECT_EQ(m.triangles, 12);
  EXPECT_EQ(m.vertices, 8);
  EXPECT_EQ(m.edges, 18);
  EXPECT_DOUBLE_EQ(m.area_mm2, 24.0);
  EXPECT_DOUBLE_EQ(m.enclosed_volume_mm3, 8.0);
  EXPECT_TRUE(m.closed);
  EXPECT_TRUE(m.edge_manifold);
  EXPECT_TRUE(m.vertex_manifold);
  EXPECT_TRUE(m.consistently_oriented);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_EQ(m.components, 1);
  EXPECT_EQ(m.boundary_edges, 0);
  EXPECT_EQ(m.non_manifold_edges, 0);
  EXPECT_EQ(m.to_json()["euler_characteristic"], 2);
}

TEST(MeshMetrics, TetrahedronExactAndFarFromOrigin) {
  TriMesh tet = testing::tetrahedron_mesh(3.0);
  for (auto& p : tet.vertices) p += glm::dvec3(1e5, -2e5, 3e5);  // volume must not lose its digits
  const MeshMetrics m = compute_mesh_metrics(tet);
  EXPECT_NEAR(m.enclosed_volume_mm3, 27.0 / 6.0, 1e-9);
  EXPECT_NEAR(m.area_mm2, (3.0 + std::sqrt(3.0)) / 2.0 * 9.0, 1e-9);
  EXPECT_EQ(m.euler_characteristic, 2);
  EXPECT_TRUE(m.closed);
}

TEST(MeshMetrics, InwardOrientationGivesNegativeVolume) {
  const MeshMetrics m = compute_mesh_metrics(testing::flipped(testing::cube_mesh(1.0)));
  EXPECT_DOUBLE_EQ(m.enclosed_volume_mm3, -1.0);
  EXPECT_TRUE(m.consistently_oriented);
}

TEST(MeshMetrics, HoleMeansOpenWithBoundaryEdges) {
  TriMesh cube = testing::cube_mesh(1.0);
  cube.triangles.pop_back();
  cube.triangles.pop_back();  // one face (a quad) missing
  const MeshMetrics m = compute_mesh_metrics(cube);
  EXPECT_FALSE(m.closed);
  EXPECT_EQ(m.boundary_edges, 4);
  EXPECT_TRUE(m.edge_manifold);
  EXPECT_EQ(m.euler_characteristic, 1);  // a disc
}

TEST(MeshMetrics, TwoDisjointSpheres) {
  const TriMesh a = testing::icosphere({{0, 0, 0}, 5.0}, 3), b = testing::icosphere({{20, 0, 0}, 3.0}, 2);
  const MeshMetrics m = compute_mesh_metrics(testing::concatenate(a, b));
  EXPECT_EQ(m.components, 2);
  EXPECT_EQ(m.euler_characteristic, 4);
  EXPECT_TRUE(m.closed);
  EXPECT_GT(m.enclosed_volume_mm3, 0.0);
}

TEST(MeshMetrics, NonManifoldEdgeAndPinchedVertex) {
  // Three triangles on one edge.
  TriMesh fin;
  fin.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  MeshMetrics m = compute_mesh_metrics(fin);
  EXPECT_EQ(m.non_manifold_edges, 1);
  EXPECT_FALSE(m.edge_manifold);
  // Two tetrahedra sharing only a vertex: every edge is fine, the shared vertex is a pinch point.
  TriMesh a = testing::tetrahedron_mesh(1.0), b = testing::tetrahedron_mesh(1.0);
  for (auto& p : b.vertices) p = -p;
  TriMesh bow = testing::concatenate(a, testing::flipped(b));  // point reflection flips orientation back
  for (auto& t : bow.triangles)
    for (auto& v : t)
      if (v == 4) v = 0;  // b's origin vertex becomes a's
  m = compute_mesh_metrics(bow);
  EXPECT_TRUE(m.edge_manifold);
  EXPECT_TRUE(m.closed);
  EXPECT_FALSE(m.vertex_manifold);
  EXPECT_EQ(m.non_manifold_vertices, 1);
  EXPECT_EQ(m.components, 1);
  EXPECT_EQ(m.vertices, 7);
}

TEST(MeshMetrics, EmptyMesh) {
  const MeshMetrics m = compute_mesh_metrics(TriMesh{});
  EXPECT_EQ(m.triangles, 0);
  EXPECT_EQ(m.components, 0);
}

}  // namespace
}  // namespace ivorybill::surface
