// Per-slice contours of an HU field for contour tiling (thesis 4.2.1): on each axial slice (constant voxel
// index k) the closed polylines where the field crosses the isovalue, by marching squares on the same field
// the isosurface uses (volume::edit_surface_field), so contours sit where the isosurface crosses the slice.
//
// Frames: points are in the slice's voxel index space (i, j), sub-voxel (linear interpolation on grid
// edges); ImageGeometry::index_to_physical((i, j, k)) gives mm LPS. Orientation: material (HU >= isovalue)
// lies on the left walking along a contour seen from +k, so outer contours run counter-clockwise in (i, j)
// (positive signed area) and holes clockwise. Saddle cells are resolved by the cell-centre mean (material
// connected when the mean of the four corners is >= isovalue). Outside the grid counts as below the
// isovalue, so every contour is closed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"

namespace ivorybill::surface {

struct SliceContour {
  std::vector<glm::dvec2> points;  // #P, voxel index space (i, j) of the slice; closed (last joins first)
  double signed_area = 0.0;        // voxel index units^2; > 0 outer, < 0 hole
  int parent = -1;                 // innermost contour of the same slice enclosing this one, -1 none
  glm::dvec2 lo{0.0}, hi{0.0};     // bounding box, index space
  bool hole() const { return signed_area < 0.0; }
};

struct SliceContours {
  std::int64_t k = 0;
  std::vector<SliceContour> contours;
  // owner[j * dims[0] + i]: the contour directly bounding the region of grid point (i, j) — an outer for a
  // material point, a hole for a non-material point inside some outer — or -1 (outside every contour).
  // Two contours of adjacent slices overlap (correspond) when they own a common grid point.
  std::vector<std::int32_t> owner;
  std::int64_t nx = 0, ny = 0;
  std::int32_t owner_at(std::int64_t i, std::int64_t j) const { return owner[static_cast<std::size_t>(j * nx + i)]; }
};

// Contours of slice k (0 <= k < dims[2]). InvalidInputError when the slice has more than max_contours
// contours (a mask that breaks into dust), naming the slice, the count and `option_name`.
SliceContours extract_slice_contours(const Volume& field, double isovalue_hu, std::int64_t k, int max_contours,
                                     const std::string& option_name = "max_contours_per_slice");

}  // namespace ivorybill::surface
