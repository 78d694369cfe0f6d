#include "phantom/sdf.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace ivorybill::phantom {
namespace {

double dot2(const glm::dvec3& v) { return glm::dot(v, v); }
double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

// Round cone (Quilez, "sdRoundCone" for arbitrary end points). When one end sphere contains the
// other the solid is that sphere; the formula below would be wrong there, so it is caught first.
double round_cone_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, double r1, double r2) {
  const glm::dvec3 ba = b - a;
  const double l2 = dot2(ba);
  const double rr = r1 - r2;
  if (l2 <= rr * rr) {  // one sphere inside the other
    return r1 >= r2 ? glm::length(p - a) - r1 : glm::length(p - b) - r2;
  }
  const double a2 = l2 - rr * rr;
  const double il2 = 1.0 / l2;
  const glm::dvec3 pa = p - a;
  const double y = glm::dot(pa, ba);
  const double z = y - l2;
  const double x2 = dot2(pa * l2 - ba * y);
  const double y2 = y * y * l2;
  const double z2 = z * z * l2;
  const double k = sgn(rr) * rr * rr * x2;
  if (sgn(z) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - r2;
  if (sgn(y) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - r1;
  return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - r1;
}

// Unsigned distance to a triangle (Quilez, "udTriangle").
double triangle_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 ba = b - a, pa = p - a;
  const glm::dvec3 cb = c - b, pb = p - b;
  const glm::dvec3 ac = a - c, pc = p - c;
  const glm::dvec3 nor = glm::cross(ba, ac);
  const double inside = sgn(glm::dot(glm::cross(ba, nor), pa)) + sgn(glm::dot(glm::cross(cb, nor), pb)) +
                        sgn(glm::dot(glm::cross(ac, nor), pc));
  double d2;
  if (inside < 2.0) {
    d2 = std::min({dot2(ba * std::clamp(glm::dot(ba, pa) / dot2(ba), 0.0, 1.0) - pa),
                   dot2(cb * std::clamp(glm::dot(cb, pb) / dot2(cb), 0.0, 1.0) - pb),
                   dot2(ac * std::clamp(glm::dot(ac, pc) / dot2(ac), 0.0, 1.0) - pc)});
  } else {
    const double d = glm::dot(nor, pa);
    d2 = d * d / dot2(nor);
  }
  return std::sqrt(d2);
}

nlohmann::json vec_json(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

glm::dvec3 vec_from(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
    throw InvalidInputError(where + "." + key + ": expected an array of 3 numbers (mm)");
  glm::dvec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) throw InvalidInputError(where + "." + key + ": expected numbers");
    v[i] = j[key][i].get<double>();
  }
  return v;
}

double num_from(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number()) throw InvalidInputError(where + "." + key + ": expected a number (mm)");
  const double v = j[key].get<double>();
  if (!(v >= 0.0) || !std::isfinite(v)) throw InvalidInputError(where + "." + key + ": expected a finite value >= 0");
  return v;
}

}  // namespace

Primitive make_sphere(const glm::dvec3& centre, double radius) {
  Primitive p;
  p.type = PrimitiveType::sphere;
  p.a = centre;
  p.ra = radius;
  return p;
}

Primitive make_round_cone(const glm::dvec3& a, const glm::dvec3& b, double ra, double rb) {
  Primitive p;
  p.type = PrimitiveType::round_cone;
  p.a = a;
  p.b = b;
  p.ra = ra;
  p.rb = rb;
  return p;
}

Primitive make_capsule(const glm::dvec3& a, const glm::dvec3& b, double r) { return make_round_cone(a, b, r, r); }

Primitive make_round_box(const glm::dvec3& centre, const glm::dmat3& axes, const glm::dvec3& half, double round) {
  Primitive p;
  p.type = PrimitiveType::round_box;
  p.a = centre;
  p.axes = axes;
  p.h = half;
  p.ra = round;
  return p;
}

Primitive make_round_triangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, double half_thickness) {
  Primitive p;
  p.type = PrimitiveType::round_triangle;
  p.a = a;
  p.b = b;
  p.c = c;
  p.ra = half_thickness;
  return p;
}

double signed_distance(const Primitive& p, const glm::dvec3& x) {
  switch (p.type) {
    case PrimitiveType::sphere:
      return glm::length(x - p.a) - p.ra;
    case PrimitiveType::round_cone:
      return round_cone_distance(x, p.a, p.b, p.ra, p.rb);
    case PrimitiveType::round_box: {
      const glm::dvec3 q = glm::abs(glm::transpose(p.axes) * (x - p.a)) - p.h;
      return glm::length(glm::max(q, glm::dvec3(0.0))) + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0) - p.ra;
    }
    case PrimitiveType::round_triangle:
      return triangle_distance(x, p.a, p.b, p.c) - p.ra;
  }
  return 1e300;
}

Aabb bounds(const Primitive& p) {
  Aabb box;
  switch (p.type) {
    case PrimitiveType::sphere:
      box.extend(p.a - glm::dvec3(p.ra));
      box.extend(p.a + glm::dvec3(p.ra));
      break;
    case PrimitiveType::round_cone:
      box.extend(p.a - glm::dvec3(p.ra));
      box.extend(p.a + glm::dvec3(p.ra));
      box.extend(p.b - glm::dvec3(p.rb));
      box.extend(p.b + glm::dvec3(p.rb));
      break;
    case PrimitiveType::round_box: {
      glm::dvec3 e(0.0);  // half extent of the rotated inner box along each world axis
      for (int axis = 0; axis < 3; ++axis) e += glm::abs(p.axes[axis]) * p.h[axis];
      box.extend(p.a - e - glm::dvec3(p.ra));
      box.extend(p.a + e + glm::dvec3(p.ra));
      break;
    }
    case PrimitiveType::round_triangle:
      for (const auto& v : {p.a, p.b, p.c}) {
        box.extend(v - glm::dvec3(p.ra));
        box.extend(v + glm::dvec3(p.ra));
      }
      break;
  }
  return box;
}

double analytic_volume(const Primitive& p) {
  constexpr double pi = std::numbers::pi;
  switch (p.type) {
    case PrimitiveType::sphere:
      return 4.0 / 3.0 * pi * p.ra * p.ra * p.ra;
    case PrimitiveType::round_cone: {
      // Convex hull of two spheres: cap of sphere a + tangent frustum + cap of sphere b.
      const double l = glm::length(p.b - p.a);
      const double d = p.ra - p.rb;
      if (l <= std::abs(d)) return 4.0 / 3.0 * pi * std::pow(std::max(p.ra, p.rb), 3);
      const double s = d / l, c = std::sqrt(1.0 - s * s);
      const auto cap = [&](double r, double h) { return pi * h * h * (3.0 * r - h) / 3.0; };
      // Tangent circles sit at axial ra*s (sphere a) and l + rb*s (sphere b), radii ra*c and rb*c.
      const double r1 = p.ra * c, r2 = p.rb * c, height = l - d * s;
      return cap(p.ra, p.ra * (1.0 + s)) + pi * height * (r1 * r1 + r1 * r2 + r2 * r2) / 3.0 +
             cap(p.rb, p.rb * (1.0 - s));
    }
    case PrimitiveType::round_box: {
      const glm::dvec3 e = 2.0 * p.h;
      const double r = p.ra;
      return e.x * e.y * e.z + 2.0 * r * (e.x * e.y + e.y * e.z + e.z * e.x) + pi * r * r * (e.x + e.y + e.z) +
             4.0 / 3.0 * pi * r * r * r;
    }
    case PrimitiveType::round_triangle: {
      // Slab over the triangle + half cylinders along the edges + sphere wedges at the corners (their
      // exterior angles sum to 2 pi, i.e. one whole sphere).
      const double area = 0.5 * glm::length(glm::cross(p.b - p.a, p.c - p.a));
      const double perimeter = glm::length(p.b - p.a) + glm::length(p.c - p.b) + glm::length(p.a - p.c);
      const double r = p.ra;
      return 2.0 * r * area + 0.5 * pi * r * r * perimeter + 4.0 / 3.0 * pi * r * r * r;
    }
  }
  return 0.0;
}

Primitive transformed(const Primitive& p, const glm::dmat3& m, const glm::dvec3& t) {
  Primitive q = p;
  q.a = m * p.a + t;
  q.b = m * p.b + t;
  q.c = m * p.c + t;
  q.axes = m * p.axes;
  return q;
}

std::string to_string(PrimitiveType t) {
  switch (t) {
    case PrimitiveType::sphere:
      return "sphere";
    case PrimitiveType::round_cone:
      return "round_cone";
    case PrimitiveType::round_box:
      return "round_box";
    case PrimitiveType::round_triangle:
      return "round_triangle";
  }
  return "?";
}

PrimitiveType parse_primitive_type(const std::string& s) {
  if (s == "sphere") return PrimitiveType::sphere;
  if (s == "round_cone") return PrimitiveType::round_cone;
  if (s == "round_box") return PrimitiveType::round_box;
  if (s == "round_triangle") return PrimitiveType::round_triangle;
  throw InvalidInputError("unknown primitive type '" + s +
                          "' (allowed: sphere, round_cone, round_box, round_triangle)");
}

nlohmann::json to_json(const Primitive& p) {
  nlohmann::json j;
  j["type"] = to_string(p.type);
  switch (p.type) {
    case PrimitiveType::sphere:
      j["centre"] = vec_json(p.a);
      j["radius"] = p.ra;
      break;
    case PrimitiveType::round_cone:
      j["a"] = vec_json(p.a);
      j["b"] = vec_json(p.b);
      j["radius_a"] = p.ra;
      j["radius_b"] = p.rb;
      break;
    case PrimitiveType::round_box:
      j["centre"] = vec_json(p.a);
      j["axis_u"] = vec_json(p.axes[0]);
      j["axis_v"] = vec_json(p.axes[1]);
      j["axis_w"] = vec_json(p.axes[2]);
      j["half_extents"] = vec_json(p.h);
      j["rounding"] = p.ra;
      break;
    case PrimitiveType::round_triangle:
      j["a"] = vec_json(p.a);
      j["b"] = vec_json(p.b);
      j["c"] = vec_json(p.c);
      j["half_thickness"] = p.ra;
      break;
  }
  return j;
}

Primitive primitive_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("type") || !j["type"].is_string())
    throw InvalidInputError(where + ".type: expected a string");
  Primitive p;
  try {
    p.type = parse_primitive_type(j["type"].get<std::string>());
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(where + ".type: " + e.what());
  }
  switch (p.type) {
    case PrimitiveType::sphere:
      return make_sphere(vec_from(j, "centre", where), num_from(j, "radius", where));
    case PrimitiveType::round_cone:
      return make_round_cone(vec_from(j, "a", where), vec_from(j, "b", where), num_from(j, "radius_a", where),
                             num_from(j, "radius_b", where));
    case PrimitiveType::round_box: {
      glm::dmat3 axes(vec_from(j, "axis_u", where), vec_from(j, "axis_v", where), vec_from(j, "axis_w", where));
      const glm::dmat3 ortho = glm::transpose(axes) * axes;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (std::abs(ortho[c][r] - (r == c ? 1.0 : 0.0)) > 1e-6)
            throw InvalidInputError(where + ".axis_u/v/w: the axes must be orthonormal");
      return make_round_box(vec_from(j, "centre", where), axes, vec_from(j, "half_extents", where),
                            num_from(j, "rounding", where));
    }
    case PrimitiveType::round_triangle:
      return make_round_triangle(vec_from(j, "a", where), vec_from(j, "b", where), vec_from(j, "c", where),
                                 num_from(j, "half_thickness", where));
  }
  return p;
}

}  // namespace ivorybill::phantom
