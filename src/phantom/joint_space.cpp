#include "phantom/joint_space.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace ivorybill::phantom {
namespace {

double distance_to(const std::vector<Primitive>& a, const glm::dvec3& p) {
  double d = std::numeric_limits<double>::infinity();
  for (const Primitive& q : a) d = std::min(d, signed_distance(q, p));
  return d;
}

// Points on a sphere, evenly spread (a Fibonacci lattice), about `spacing` mm apart.
template <class Visit>
void sphere_points(const glm::dvec3& c, double r, double spacing, Visit&& visit) {
  const int n = std::max(8, static_cast<int>(std::ceil(4.0 * std::numbers::pi * r * r / (spacing * spacing))));
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z), phi = golden * i;
    visit(c + r * glm::dvec3(rho * std::cos(phi), rho * std::sin(phi), z));
  }
}

}  // namespace

double gap_between(const std::vector<Primitive>& a, const std::vector<Primitive>& b) {
  constexpr double spacing = 0.15;
  double best = std::numeric_limits<double>::infinity();
  for (const Primitive& q : b) {
    if (q.type != PrimitiveType::sphere && q.type != PrimitiveType::round_cone)
      throw Error("gap_between: only spheres and round cones can be sampled");
    const glm::dvec3 axis = q.type == PrimitiveType::sphere ? glm::dvec3(0.0) : q.b - q.a;
    const double length = glm::length(axis);
    // A round cone is the hull of the spheres swept along its axis: spheres every `spacing` cover it (the hull's
    // flank lies at most a hair outside them for the slight tapers of bones).
    const int steps = length > 0.0 ? static_cast<int>(std::ceil(length / spacing)) : 0;
    for (int s = 0; s <= steps; ++s) {
      const double t = steps > 0 ? static_cast<double>(s) / steps : 0.0;
      const glm::dvec3 c = q.a + t * axis;
      const double r = q.type == PrimitiveType::sphere ? q.ra : q.ra + t * (q.rb - q.ra);
      // Far spheres cannot hold the closest point: skip them without sampling.
      if (distance_to(a, c) - r > best + spacing) continue;
      sphere_points(c, r, spacing, [&](const glm::dvec3& p) { best = std::min(best, distance_to(a, p)); });
    }
  }
  return best;
}

double solve_for_gap(const std::function<double(double)>& gap, double target, double lo, double hi) {
  const double g_lo = gap(lo), g_hi = gap(hi);
  if (g_lo <= target) return lo;  // even the smallest s leaves no more than the target
  if (g_hi >= target) return hi;
  for (int i = 0; i < 40 && hi - lo > 1e-4; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gap(mid) > target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace ivorybill::phantom
