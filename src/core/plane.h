// An oriented plane in 3-D (mm, LPS): the points x with dot(normal, x - point) = 0. The normal is a unit
// vector; the positive side is where dot(normal, x - point) > 0.
#pragma once

#include <glm/glm.hpp>

namespace ivorybill {

struct Plane {
  glm::dvec3 normal{1.0, 0.0, 0.0};  // unit
  glm::dvec3 point{0.0};             // any point on the plane, mm LPS

  double signed_distance(const glm::dvec3& x) const { return glm::dot(normal, x - point); }  // mm
  double offset() const { return glm::dot(normal, point); }  // d in dot(normal, x) = d, mm
  glm::dvec3 project(const glm::dvec3& x) const { return x - signed_distance(x) * normal; }
  glm::dvec3 reflect(const glm::dvec3& x) const { return x - 2.0 * signed_distance(x) * normal; }
  Plane flipped() const { return {-normal, point}; }
};

}  // namespace ivorybill
