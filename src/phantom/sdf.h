// Signed-distance primitives of the phantom specimen. All points and lengths are mm in one Cartesian
// frame (the phantom uses LPS); a signed distance is < 0 inside, > 0 outside, and every primitive here is
// an exact Euclidean distance (so each is Lipschitz-1). Formulas follow I. Quilez, "distance functions"
// (iquilezles.org/articles/distfunctions): round cone, round box, triangle.
#pragma once

#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace ivorybill::phantom {

// Axis-aligned box, mm.
struct Aabb {
  glm::dvec3 lo{1e300};
  glm::dvec3 hi{-1e300};
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  void extend(const glm::dvec3& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  void extend(const Aabb& b) {
    if (!b.empty()) {
      extend(b.lo);
      extend(b.hi);
    }
  }
  Aabb expanded(double r) const { return {lo - glm::dvec3(r), hi + glm::dvec3(r)}; }
  bool overlaps(const Aabb& b) const {
    return lo.x <= b.hi.x && b.lo.x <= hi.x && lo.y <= b.hi.y && b.lo.y <= hi.y && lo.z <= b.hi.z && b.lo.z <= hi.z;
  }
  bool contains(const Aabb& b) const {
    return lo.x <= b.lo.x && lo.y <= b.lo.y && lo.z <= b.lo.z && hi.x >= b.hi.x && hi.y >= b.hi.y && hi.z >= b.hi.z;
  }
};

enum class PrimitiveType {
  sphere,          // centre a, radius ra
  round_cone,      // segment a-b swept by a sphere whose radius goes linearly ra (at a) -> rb (at b); a
                   // capsule when ra == rb; egg-shaped when |a-b| is small against the radii
  round_box,       // centre a, axes = columns of `axes` (orthonormal), half extents h of the inner box,
                   // rounded by ra (outer half extent = h + ra)
  round_triangle,  // triangle a, b, c thickened by ra on both sides: a sheet of thickness 2 ra with
                   // rounded rim (patagium, feather vanes)
};

struct Primitive {
  PrimitiveType type = PrimitiveType::sphere;
  glm::dvec3 a{0.0}, b{0.0}, c{0.0};
  double ra = 0.0, rb = 0.0;
  glm::dvec3 h{0.0};
  glm::dmat3 axes{1.0};
};

Primitive make_sphere(const glm::dvec3& centre, double radius);
Primitive make_round_cone(const glm::dvec3& a, const glm::dvec3& b, double ra, double rb);
Primitive make_capsule(const glm::dvec3& a, const glm::dvec3& b, double r);
Primitive make_round_box(const glm::dvec3& centre, const glm::dmat3& axes, const glm::dvec3& half, double round);
Primitive make_round_triangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, double half_thickness);

// Exact signed distance, mm.
double signed_distance(const Primitive& p, const glm::dvec3& x);
// Tight axis-aligned bounds of the primitive's solid, mm.
Aabb bounds(const Primitive& p);
// Exact solid volume, mm^3, for a primitive alone (used by tests as a known answer).
double analytic_volume(const Primitive& p);
// Applies x -> m * x + t to the primitive (m orthogonal, det may be -1 for the mirrored wing).
Primitive transformed(const Primitive& p, const glm::dmat3& m, const glm::dvec3& t);

std::string to_string(PrimitiveType t);
PrimitiveType parse_primitive_type(const std::string& s);  // throws InvalidInputError
nlohmann::json to_json(const Primitive& p);
Primitive primitive_from_json(const nlohmann::json& j, const std::string& where);  // throws InvalidInputError

}  // namespace ivorybill::phantom
