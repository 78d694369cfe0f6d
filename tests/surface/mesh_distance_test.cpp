// Mesh-to-mesh distance on shapes of known distance (concentric icospheres, shifted cubes), the BVH
// against brute force and VTK's vtkStaticCellLocator, and the speed on ~80k x ~80k triangles.
#include "surface/mesh_distance.h"

#include <chrono>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkGenericCell.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStaticCellLocator.h>

#include "core/error.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

using testing::icosphere;
using testing::Sphere;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double brute_force_distance(const TriMesh& m, const glm::dvec3& p) {
  // Dense sampling is not exact; instead the exact distance by projecting on every triangle (the same
  // Voronoi-region formula written independently as a minimisation over edges and the plane).
  double best = 1e300;
  for (const auto& t : m.triangles) {
    const glm::dvec3 a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
    const glm::dvec3 n = glm::normalize(glm::cross(b - a, c - a));
    const glm::dvec3 q = p - glm::dot(p - a, n) * n;
    // Inside test by barycentric signs.
    const double s0 = glm::dot(glm::cross(b - a, q - a), n), s1 = glm::dot(glm::cross(c - b, q - b), n),
                 s2 = glm::dot(glm::cross(a - c, q - c), n);
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) {
      best = std::min(best, glm::length(p - q));
      continue;
    }
    for (int e = 0; e < 3; ++e) {
      const glm::dvec3 u = m.vertices[t[e]], v = m.vertices[t[(e + 1) % 3]];
      const double tt = std::clamp(glm::dot(p - u, v - u) / glm::dot(v - u, v - u), 0.0, 1.0);
      best = std::min(best, glm::length(p - (u + tt * (v - u))));
    }
  }
  return best;
}

TEST(MeshDistance, ConcentricSpheresKnownDistanceAndSign) {
  const TriMesh inner = icosphere({{1.0, -2.0, 0.5}, 10.0}, 4), outer = icosphere({{1.0, -2.0, 0.5}, 12.0}, 5);
  MeshDistanceOptions o;
  o.signed_distance = true;
  o.voxel_size_mm = 0.5;
  const auto in_to_out = mesh_distance(inner, outer, o);
  ASSERT_EQ(in_to_out.vertex_distance_mm.size(), inner.vertices.size());
  // The facets of the level-5 outer sphere (edge ~0.7 mm) lie inside the true sphere by < 0.02 mm.
  for (double d : in_to_out.vertex_distance_mm) EXPECT_NEAR(d, -2.0, 0.03);
  EXPECT_NEAR(in_to_out.summary.mean_mm, 2.0, 0.03);
  EXPECT_NEAR(in_to_out.summary.mean_voxels, 4.0, 0.06);
  EXPECT_NEAR(in_to_out.signed_mean_mm, -2.0, 0.03);
  const auto out_to_in = mesh_distance(outer, inner, o);
  // Outer vertices to the level-4 inner facets (edge ~1.2 mm, sagitta up to ~0.1 mm).
  for (double d : out_to_in.vertex_distance_mm) EXPECT_NEAR(d, 2.0, 0.12);
  const auto sym = symmetric_mesh_distance(inner, outer, o);
  EXPECT_NEAR(sym.hausdorff_mm, 2.0, 0.12);
  EXPECT_GE(sym.hausdorff_mm, 2.0);
}

TEST(MeshDistance, ShiftedCubeHausdorff) {
  const TriMesh a = testing::cube_mesh(10.0);
  TriMesh b = a;
  for (auto& v : b.vertices) v.x += 0.5;
  const auto s = symmetric_mesh_distance(a, b, {});
  EXPECT_NEAR(s.hausdorff_mm, 0.5, 1e-9);
  EXPECT_NEAR(s.a_to_b.summary.max_mm, 0.5, 1e-9);
  // Faces at x = 0 move by 0.5 (area 100 of 600); faces at x = 10 likewise; the four side faces lie
  // in the shifted cube's side faces except the 0.5-wide strip sticking out at x < 0.5.
  EXPECT_GT(s.a_to_b.summary.mean_mm, 0.1);
  EXPECT_LT(s.a_to_b.summary.mean_mm, 0.25);
}

TEST(MeshDistance, MatchesBruteForceAndInsideOutside) {
  const Sphere sphere{{3.0, 1.0, -2.0}, 15.0};
  const TriMesh m = icosphere(sphere, 3);
  const MeshDistanceField field(m);
  ASSERT_TRUE(field.closed());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-25.0, 25.0);
  for (int i = 0; i < 400; ++i) {
    const glm::dvec3 p = sphere.centre + glm::dvec3(u(rng), u(rng), u(rng));
    const double exact = brute_force_distance(m, p);
    EXPECT_NEAR(field.unsigned_distance(p), exact, 1e-9);
    const double true_sdf = glm::length(p - sphere.centre) - sphere.radius;
    if (std::abs(true_sdf) > 0.5) {
      EXPECT_EQ(field.signed_distance(p) < 0.0, true_sdf < 0.0) << "at " << true_sdf;
    }
  }
}

TEST(MeshDistance, Errors) {
  TriMesh open = testing::cube_mesh(1.0);
  open.triangles.pop_back();
  EXPECT_THROW(MeshDistanceField(TriMesh{}), InvalidInputError);
  MeshDistanceOptions o;
  o.signed_distance = true;
  EXPECT_THROW(mesh_distance(testing::cube_mesh(1.0), open, o), InvalidInputError);
  EXPECT_THROW(mesh_distance(TriMesh{}, open, {}), InvalidInputError);
  TriMesh bad = open;
  bad.triangles[0][0] = 99;
  EXPECT_THROW(MeshDistanceField{bad}, InvalidInputError);
  o.signed_distance = false;
  o.voxel_size_mm = 0.0;
  EXPECT_THROW(mesh_distance(open, open, o), ConfigError);
}

// ~80k x ~80k triangles (level-6 icospheres, one perturbed): the BVH against vtkStaticCellLocator on the
// same queries, and brute force on a sample of them. Prints the times.
TEST(MeshDistance, SpeedAgainstVtkLocatorAndBruteForce) {
  TriMesh a = icosphere({{0.0, 0.0, 0.0}, 40.0}, 6);
  TriMesh b = icosphere({{0.7, -0.4, 0.3}, 39.0}, 6);
  for (auto& v : b.vertices) v *= glm::dvec3(1.0 + 0.05 * std::sin(v.y * 0.2), 1.0, 1.0);
  auto t0 = std::chrono::steady_clock::now();
  const MeshDistanceField field(b);
  const double build_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  MeshDistanceOptions o;
  o.signed_distance = true;
  const auto r = mesh_distance(a, field, o);
  const double query_s = seconds_since(t0);
  const std::size_t queries = a.vertices.size() * 2 + a.triangles.size() * 3;  // signed vertices + summary samples

  // VTK: the locator on the same triangles, vertex queries only.
  vtkNew<vtkPoints> pts;
  for (const auto& v : b.vertices) pts->InsertNextPoint(v.x, v.y, v.z);
  vtkNew<vtkCellArray> cells;
  for (const auto& t : b.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    cells->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetPolys(cells);
  t0 = std::chrono::steady_clock::now();
  vtkNew<vtkStaticCellLocator> locator;
  locator->SetDataSet(poly);
  locator->BuildLocator();
  double max_diff = 0.0;
  vtkNew<vtkGenericCell> cell;
  for (std::size_t v = 0; v < a.vertices.size(); ++v) {
    double x[3] = {a.vertices[v].x, a.vertices[v].y, a.vertices[v].z}, closest[3], d2;
    vtkIdType cell_id;
    int sub;
    locator->FindClosestPoint(x, closest, cell, cell_id, sub, d2);
    max_diff = std::max(max_diff, std::abs(std::sqrt(d2) - std::abs(r.vertex_distance_mm[v])));
  }
  const double vtk_s = seconds_since(t0);
  EXPECT_LT(max_diff, 1e-4);  // vtkPoints hold floats

  // The same vertex queries, one thread, as the VTK loop above.
  t0 = std::chrono::steady_clock::now();
  double checksum = 0.0;
  for (const auto& v : a.vertices) checksum += field.unsigned_distance(v);
  const double ours_serial_s = seconds_since(t0);
  EXPECT_GT(checksum, 0.0);

  t0 = std::chrono::steady_clock::now();
  const int brute = 100;
  for (int i = 0; i < brute; ++i) {
    const std::size_t v = (i * 7919u) % a.vertices.size();
    EXPECT_NEAR(brute_force_distance(b, a.vertices[v]), std::abs(r.vertex_distance_mm[v]), 1e-9);
  }
  const double brute_per_query = seconds_since(t0) / brute;
  const double ours_per_query = query_s / static_cast<double>(queries);
  std::printf(
      "mesh distance %zu x %zu triangles: build %.3f s, %zu queries %.3f s (%.2f us each, all threads); "
      "vtkStaticCellLocator build+%zu queries %.3f s (%.2f us each, one thread); brute force %.1f us/query "
      "(x%.0f slower per query); one thread, vertex queries: ours %.2f us, VTK/ours %.1f\n",
      a.triangles.size(), b.triangles.size(), build_s, queries, query_s, 1e6 * ours_per_query, a.vertices.size(), vtk_s,
      1e6 * vtk_s / a.vertices.size(), 1e6 * brute_per_query, brute_per_query / ours_per_query,
      1e6 * ours_serial_s / a.vertices.size(), vtk_s / ours_serial_s);
  // A guard against a hang or an accidental O(n^2) (brute force over these meshes takes minutes), not a
  // benchmark: the times are printed above for the record.
  EXPECT_LT(build_s + query_s, 20.0);
}

}  // namespace
}  // namespace ivorybill::surface
