// Joint spaces of the phantom: the smallest gap between the bones that meet at a joint, measured on their signed
// distance primitives, and set to a wanted value by moving or sizing one articular end.
#pragma once

#include <functional>
#include <vector>

#include "phantom/sdf.h"

namespace ivorybill::phantom {

// Smallest gap between the solids `a` and `b` (unions of primitives), mm; negative when they overlap (then the
// depth of the overlap, approximately). `b` holds spheres and round cones only. Sampled on the surfaces of b's
// primitives every ~0.15 mm: any point of b lies at least the gap away from a, and the closest lies on b's surface.
double gap_between(const std::vector<Primitive>& a, const std::vector<Primitive>& b);

// Finds s in [lo, hi] with gap(s) = target for a gap that decreases as s grows (bisection, 40 steps) and returns it;
// when the target is out of reach, the end of the interval closest to it.
double solve_for_gap(const std::function<double(double)>& gap, double target, double lo, double hi);

}  // namespace ivorybill::phantom
