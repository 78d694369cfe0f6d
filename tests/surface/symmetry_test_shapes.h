// Shapes for the symmetry and mirroring tests: a deformed icosphere, mirror-symmetric about its body
// y = 0 plane (the radius depends on y only through y^2), tessellated without that symmetry, then placed
// by a known rotation and offset.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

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

namespace ivorybill::surface::testing {

// A random blob: a sphere with `lumps` Gaussian bumps of random place, height and width (a fixed
// generator, so the shape is the same on every platform). No mirror plane maps much of it onto itself.
inline std::function<double(const glm::dvec3&)> random_blob(int lumps, std::uint32_t seed) {
  std::vector<glm::dvec4> bumps;  // centre direction, height
  std::vector<double> widths;
  std::uint64_t state = seed;
  auto uniform = [&]() {  // splitmix64
    state += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
  };
  for (int k = 0; k < lumps; ++k) {
    const double z = 2.0 * uniform() - 1.0, phi = 2.0 * 3.14159265358979323846 * uniform(), r = std::sqrt(1.0 - z * z);
    bumps.push_back({r * std::cos(phi), r * std::sin(phi), z, 0.1 + 0.3 * uniform()});
    widths.push_back(0.04 + 0.12 * uniform());
  }
  return [bumps, widths](const glm::dvec3& u) {
    double r = 1.0;
    for (std::size_t k = 0; k < bumps.size(); ++k) {
      const glm::dvec3 c(bumps[k]);
      r += bumps[k].w * std::exp(-glm::dot(u - c, u - c) / widths[k]);
    }
    return r;
  };
}

}  // namespace ivorybill::surface::testing

namespace ivorybill::surface::testing {

// A bird in small: the egg as body (40 x 20 x 25 mm half-axes, mirror plane y = 0) with two flat
// elliptic wings (30 x 10 x 2.5 mm) rooted at y = +-16 mm and reaching out along +-y; the left (+y) wing
// turned by left_wing_turn_deg about the body's x axis through its root (raised). Placed by a known
// rotation and offset like placed_shape; each part is its own closed surface, all of the same
// subdivision level (so the wings are meshed about four times as densely as the body).
inline PlacedShape small_bird(double left_wing_turn_deg, int levels = 4) {
  const glm::dmat3 place =
      glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(17.0), glm::normalize(glm::dvec3(0.4, -1.0, 0.7))));
  const glm::dvec3 offset(6.0, -4.0, 11.0);
  const glm::dmat3 q = glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.37, glm::normalize(glm::dvec3(0.3, 0.8, -0.5))));
  PlacedShape s;
  auto add = [&](const TriMesh& part) {
    const auto base = static_cast<std::int32_t>(s.mesh.vertices.size());
    for (const auto& v : part.vertices) s.mesh.vertices.push_back(place * v + offset);
    for (const auto& t : part.triangles) s.mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  };
  TriMesh body = icosphere({{0.0, 0.0, 0.0}, 1.0}, levels);
  const TriMesh unit_wing = icosphere({{0.0, 0.0, 0.0}, 1.0}, levels);
  for (auto& v : body.vertices) {
    const glm::dvec3 u = q * v;
    v = glm::dvec3(40.0, 20.0, 25.0) * (egg_radius(u) * u);
  }
  add(body);
  for (double side : {1.0, -1.0}) {
    const glm::dvec3 root(0.0, 16.0 * side, 4.0);
    const glm::dmat3 turn = glm::dmat3(
        glm::rotate(glm::dmat4(1.0), glm::radians(side > 0.0 ? left_wing_turn_deg : 0.0), glm::dvec3(1.0, 0.0, 0.0)));
    TriMesh wing = unit_wing;
    for (auto& v : wing.vertices) {
      const glm::dvec3 w = root + glm::dvec3(-4.0, 28.0 * side, 0.0) + glm::dvec3(10.0, 30.0, 2.5) * (q * v);
      v = root + turn * (w - root);
    }
    add(wing);
  }
  s.truth = {place * glm::dvec3(0.0, 1.0, 0.0), offset};
  return s;
}

}  // namespace ivorybill::surface::testing
