// The boundary of a tetrahedral mesh: the triangles that belong to one tetrahedron only, oriented outward
// (counter-clockwise seen from outside), and their nodes. The membrane's surface for distances and pictures,
// and the node sets a test prescribes on a whole boundary.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "fem/fem_model.h"

namespace ivorybill::fem {

std::vector<std::array<std::int32_t, 3>> boundary_triangles(const FemModel& model);

// The nodes of boundary_triangles, ascending.
std::vector<std::int32_t> boundary_nodes(const FemModel& model);

}  // namespace ivorybill::fem
