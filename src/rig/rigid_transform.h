// A rigid transform of the specimen frame (mm, LPS): x' = rotation x + translation, rotation proper
// orthonormal. Used for bone motion between scanned poses (rigid registration) and for the bone poses
// the functional joint estimators take.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

namespace ivorybill::rig {

struct RigidTransform {
  glm::dmat3 rotation{1.0};
  glm::dvec3 translation{0.0};  // mm

  glm::dvec3 apply(const glm::dvec3& p) const { return rotation * p + translation; }
  glm::dvec3 apply_vector(const glm::dvec3& v) const { return rotation * v; }
  RigidTransform inverse() const {
    const glm::dmat3 rt = glm::transpose(rotation);
    return {rt, -(rt * translation)};
  }
  // (a * b)(x) = a(b(x))
  friend RigidTransform operator*(const RigidTransform& a, const RigidTransform& b) {
    return {a.rotation * b.rotation, a.rotation * b.translation + a.translation};
  }
};

// Rotation angle of a rotation matrix, degrees in [0, 180].
inline double rotation_angle_deg(const glm::dmat3& r) {
  const double c = std::clamp(0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

// Rotation by angle_rad about a unit axis (Rodrigues).
inline glm::dmat3 axis_angle_rotation(const glm::dvec3& axis, double angle_rad) {
  const glm::dvec3 k = glm::normalize(axis);
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const glm::dmat3 kx(0.0, k.z, -k.y, -k.z, 0.0, k.x, k.y, -k.x, 0.0);  // columns: [k]_x
  return glm::dmat3(1.0) + s * kx + (1.0 - c) * (kx * kx);
}

// The rotation turning unit a onto unit b (the shortest arc; a half turn about any normal when opposite).
inline glm::dmat3 rotation_between(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 n = glm::cross(a, b);
  const double s = glm::length(n), c = glm::dot(a, b);
  if (s < 1e-12) {
    if (c > 0) return glm::dmat3(1.0);
    const glm::dvec3 any = std::abs(a.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    return axis_angle_rotation(glm::cross(a, any), 3.14159265358979323846);
  }
  return axis_angle_rotation(n / s, std::atan2(s, c));
}

}  // namespace ivorybill::rig
