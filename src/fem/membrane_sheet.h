// A thin membrane's closed solid surface from its voxels, built so that a tetrahedral mesh of it has the
// quality and the layers an FEM needs. Marching cubes of a sheet one or two voxels thick gives a bumpy,
// staircase double surface whose two sides nearly touch; here instead:
//   1. the sheet's plane (principal axes of the voxel centres) and, over it, the occupied cells of a grid of one
//      voxel, closed by one cell and with holes filled: the outline; each cell's mean offset from the plane,
//      smoothed: the mid-surface as a height field;
//   2. the outline's signed distance, smoothed over a cell, and an equilateral lattice of the target edge over it:
//      the triangles inside are kept, the rim's vertices moved onto the outline, the inner ones relaxed: a disc of
//      near-equilateral triangles;
//   3. lifted onto the height field (the mid-surface) and offset by half the thickness along the vertex normals
//      each way: top and bottom, joined by a rim wall. The mid-surface stays inside as interior facets, so TetGen
//      puts at least two tetrahedra through the thickness (none can cross the mid-surface).
// The slab is checked for self-intersections (TetGen -d, with the interior facets); where the mid-surface bends
// tighter than half the thickness the sides cross, and the height field is smoothed fourfold more, up to three
// times, until they do not.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/tri_mesh.h"

namespace ivorybill::fem {

struct MembraneSheetOptions {
  double thickness_mm = 1.2;
  double edge_mm = 1.8;          // the mid-surface's triangle edge
  double cell_mm = 1.0;          // the outline's grid: about one voxel
  int smoothing_iterations = 8;  // of the height field and the outline's distance
};

struct MembraneSheet {
  TriMesh mid_surface;  // an open disc, counter-clockwise seen from the +normal side
  // The closed slab: vertices top (n), mid (n), bottom (n) for the mid-surface's n vertices, in that order;
  // triangles top, bottom and the rim wall (split at the mid-surface's rim), outward.
  TriMesh surface;
  // The mid-surface's triangles as indices into surface.vertices: facets inside the slab.
  std::vector<std::array<std::int32_t, 3>> interior_triangles;
  std::vector<std::int32_t> rim;  // mid-surface vertices on its boundary (indices into mid_surface.vertices)
  glm::dvec3 centroid{0.0}, normal{0.0, 0.0, 1.0};
  double area_mm2 = 0.0;         // of the mid-surface
  int smoothing_iterations = 0;  // of the height field, as many as the self-intersection check needed
};

// points: the membrane's voxel centres (mm); preferred_normal picks the normal's sign (e.g. the joint triangle's).
// InvalidInputError when there are too few points for a sheet (fewer than 10), the outline holds no triangle of
// the target edge (the membrane is smaller than its mesh can resolve: the message gives both sizes), the slab
// still intersects itself after the extra smoothing, or the options are out of range (non-positive sizes, an
// edge below the cell).
MembraneSheet membrane_sheet(const std::vector<glm::dvec3>& points, const glm::dvec3& preferred_normal,
                             const MembraneSheetOptions& options);

}  // namespace ivorybill::fem
