// Planar triangulation of a polygon with holes, for the end caps of contour tiling (a contour with no
// partner on the next slice). Internal to the surface library; CGAL is confined to contour_caps.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::surface::detail {

// rings[0] is the outer boundary, rings[1..] holes inside it (any orientation, simple, not crossing each
// other); ids[r][p] is the vertex id of rings[r][p] (any value, negative too). Returns triangles of vertex ids covering the region
// inside rings[0] and outside the holes, counter-clockwise in the 2D frame of the points. A constrained
// Delaunay triangulation (exact predicates) adds no vertices for non-crossing rings.
std::vector<std::array<std::int32_t, 3>> triangulate_polygon_with_holes(const std::vector<std::vector<glm::dvec2>>& rings,
                                                                        const std::vector<std::vector<std::int32_t>>& ids);

}  // namespace ivorybill::surface::detail
