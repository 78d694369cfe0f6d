// Shapes for the symmetry and mirroring tests: a deformed icosphere, mirror-symmetric about its body
// y = 0 plane (the radius depends on y only through y^2), tessellated without that symmetry, then placed
// by a known rotation and offset.
#pragma once

#include <cmath>
#include <functional>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "core/plane.h"
#include "core/tri_mesh.h"
#include "surface_fixtures.h"

namespace ivorybill::surface::testing {

struct PlacedShape {
  TriMesh mesh;
  Plane truth;  // the mirror plane in the placed frame
};

// radius(u) for a unit direction u in the body frame; scale stretches the body axes (mm).
inline PlacedShape placed_shape(const std::function<double(const glm::dvec3&)>& radius, const glm::dvec3& scale,
                                double angle_deg, const glm::dvec3& axis, const glm::dvec3& offset, int levels = 5) {
  const TriMesh unit = icosphere({{0.0, 0.0, 0.0}, 1.0}, levels);
  // Turn the tessellation away from the body axes so it is not itself symmetric about y = 0.
  const glm::dmat3 q = glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.37, glm::normalize(glm::dvec3(0.3, 0.8, -0.5))));
  const glm::dmat3 place = glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(angle_deg), glm::normalize(axis)));
  PlacedShape s;
  s.mesh.triangles = unit.triangles;
  for (const auto& v : unit.vertices) {
    const glm::dvec3 u = q * v;
    s.mesh.vertices.push_back(place * (scale * (radius(u) * u)) + offset);
  }
  s.truth = {place * glm::dvec3(0.0, 1.0, 0.0), offset};
  return s;
}

// A pear with a blunt front and a flat belly: asymmetric front-back and top-bottom, symmetric left-right.
// No linear terms: 1 + a.u is nearly a shifted sphere, and an ellipsoid has three mirror planes.
inline double egg_radius(const glm::dvec3& u) {
  return 1.0 + 0.3 * u.x * u.z + 0.3 * u.x * u.x * u.x - 0.25 * u.z * u.z * u.z + 0.1 * u.y * u.y;
}

}  // namespace ivorybill::surface::testing
