// A membrane's slab from its voxels: a gently curved triangular sheet one voxel thick gives a closed, outward
// slab whose mid-surface covers the triangle's area, and TetGen's mesh of it, with the mid-surface as interior
// facets, has every tetrahedron on one side of the mid-surface (at least two through the thickness).
#include "fem/membrane_sheet.h"

#include <cmath>
#include <map>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "fem/tet_meshing.h"

namespace ivorybill::fem {
namespace {

double bend(double x) { return 0.004 * x * x; }  // the sheet's mid-surface z over x (mm)

// Voxel centres (1 mm grid) of the triangle (0,0)-(40,0)-(0,30) bent as z = bend(x), one voxel across.
std::vector<glm::dvec3> sheet_voxels() {
  std::vector<glm::dvec3> p;
  for (int y = 0; y <= 30; ++y)
    for (int x = 0; x <= 40; ++x)
      if (x / 40.0 + y / 30.0 <= 1.0) p.emplace_back(x, y, std::round(bend(x)));
  return p;
}

double enclosed_volume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += glm::dot(m.vertices[static_cast<std::size_t>(t[0])],
                  glm::cross(m.vertices[static_cast<std::size_t>(t[1])], m.vertices[static_cast<std::size_t>(t[2])])) /
         6.0;
  return v;
}

TEST(MembraneSheet, BentTriangleGivesAClosedSlabOfTheSheetsAreaAndThickness) {
  MembraneSheetOptions o;
  o.thickness_mm = 1.2;
  o.edge_mm = 1.8;
  const MembraneSheet s = membrane_sheet(sheet_voxels(), {0, 0, 1}, o);
  std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
  for (const auto& t : s.surface.triangles)
    for (int k = 0; k < 3; ++k)
      ++edges[std::minmax(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)])];
  int open = 0;
  for (const auto& [e, n] : edges) open += n != 2;
  const double volume = enclosed_volume(s.surface);
  std::printf(
      "[ sheet ] %zu mid-surface triangles, area %.1f mm^2 (triangle 600 mm^2 + its rim), slab volume %.1f "
      "mm^3 (area x thickness %.1f), %zu rim vertices\n",
      s.mid_surface.triangles.size(), s.area_mm2, volume, s.area_mm2 * o.thickness_mm, s.rim.size());
  EXPECT_EQ(open, 0);
  EXPECT_GT(s.normal.z, 0.99);
  // The voxel outline reaches half a voxel past the triangle: about 600 + 0.5 * perimeter (120 mm).
  EXPECT_NEAR(s.area_mm2, 660.0, 50.0);
  EXPECT_NEAR(volume, s.area_mm2 * o.thickness_mm, 0.03 * s.area_mm2 * o.thickness_mm);

  TetMeshOptions mo;
  mo.max_radius_edge = 2.0;  // TetGen's guaranteed bound where the input's angles allow
  mo.max_volume_mm3 = std::pow(o.edge_mm, 3) / (6.0 * std::sqrt(2.0));  // a regular tetrahedron of the edge
  const TetMeshResult r = tetrahedralize_surface(s.surface, {}, mo, s.interior_triangles);
  // Offsets of the nodes from the mid-surface along z (the sheet is nearly flat, so the mid-surface is a height
  // field over xy): a tetrahedron through the whole thickness would have nodes on both sides.
  const auto mid_z = [&](const glm::dvec3& x) {
    double best = 1e9, z = 0.0;
    for (const auto& t : s.mid_surface.triangles) {
      const glm::dvec3 a = s.mid_surface.vertices[static_cast<std::size_t>(t[0])],
                       b = s.mid_surface.vertices[static_cast<std::size_t>(t[1])],
                       c = s.mid_surface.vertices[static_cast<std::size_t>(t[2])];
      const double d = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
      const double l1 = ((b.x - x.x) * (c.y - x.y) - (c.x - x.x) * (b.y - x.y)) / d;
      const double l2 = ((c.x - x.x) * (a.y - x.y) - (a.x - x.x) * (c.y - x.y)) / d;
      const double l3 = 1.0 - l1 - l2;
      const double outside = std::max({-l1, -l2, -l3, 0.0});  // 0 inside; the rim's nodes may lie just past it
      if (outside < best) best = outside, z = l1 * a.z + l2 * b.z + l3 * c.z;
    }
    return z;
  };
  int crossing = 0;
  for (const Tet4& t : r.model.tets) {
    double lo = 1e9, hi = -1e9;
    for (std::int32_t n : t) {
      const glm::dvec3& x = r.model.nodes[static_cast<std::size_t>(n)];
      const double off = x.z - mid_z(x);
      lo = std::min(lo, off);
      hi = std::max(hi, off);
    }
    crossing += lo < -0.05 && hi > 0.05;
  }
  std::printf(
      "[ sheet ] TetGen \"%s\": %lld tets, %lld nodes, worst radius-edge %.2f, worst dihedral %.1f deg, "
      "volume %.4f mm^3 of %.4f; %d tets across the mid-surface\n",
      r.switches.c_str(), static_cast<long long>(r.quality.tetrahedra), static_cast<long long>(r.quality.nodes),
      r.quality.worst_radius_edge, r.quality.worst_min_dihedral_deg, r.quality.total_volume_mm3, volume, crossing);
  EXPECT_EQ(crossing, 0);
  std::printf("[ sheet ] %lld tets above radius-edge 2, %lld below 10 degrees dihedral\n",
              static_cast<long long>(r.quality.above_radius_edge_bound),
              static_cast<long long>(r.quality.below_dihedral_bound));
  EXPECT_NEAR(r.quality.total_volume_mm3, volume, 1e-4 * volume);
  // TetGen's bound is not met next to the rim walls, whose triangles (half the thickness by an edge) have 18
  // degree angles between input segments: 415 of 28749 tetrahedra (1.4 %) on this sheet.
  EXPECT_LT(r.quality.above_radius_edge_bound, r.quality.tetrahedra * 3 / 100);
  EXPECT_LT(r.quality.below_dihedral_bound, r.quality.tetrahedra / 1000);  // 17
}

TEST(MembraneSheet, RefusesTooFewVoxelsAndAnEdgeLargerThanTheMembrane) {
  EXPECT_THROW(membrane_sheet({{0, 0, 0}, {1, 0, 0}}, {0, 0, 1}, {}), InvalidInputError);
  MembraneSheetOptions huge;
  huge.edge_mm = 200.0;
  try {
    membrane_sheet(sheet_voxels(), {0, 0, 1}, huge);
    FAIL() << "a 200 mm edge meshed a 40 mm sheet";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("smaller than its mesh can resolve"));
  }
}

}  // namespace
}  // namespace ivorybill::fem
