// Correspondence between the contours of two adjacent slices for contour tiling: contour a (slice k) and b
// (slice k+1) correspond when they are of the same kind (both outer or both holes) and own a common grid
// point (SliceContours::owner), i.e. the material region just inside outer a overlaps that of outer b (for
// holes: the empty region). This is overlap of the mask rows, so a nested island inside a cavity does not
// correspond with the wall around the cavity, and a hole never pairs with an outer. The connected groups of
// this bipartite graph are tiled together; a group with contours on one side only is capped.
#pragma once

#include <utility>
#include <vector>

#include "surface/slice_contours.h"

namespace ivorybill::surface {

struct ContourGroup {
  std::vector<int> lower;  // contour indices on slice k
  std::vector<int> upper;  // contour indices on slice k+1
  bool branching() const { return lower.size() > 1 || upper.size() > 1; }
};

struct SlabCorrespondence {
  std::vector<std::pair<int, int>> edges;  // (lower, upper) contour index pairs, sorted, unique
  std::vector<ContourGroup> groups;        // connected components; every contour of both slices in exactly one
};

// The two slices must come from the same field grid (same nx, ny); InvalidInputError otherwise.
SlabCorrespondence correspond_contours(const SliceContours& lower, const SliceContours& upper);

}  // namespace ivorybill::surface
