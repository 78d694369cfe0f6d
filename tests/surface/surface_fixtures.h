// Fixtures for the surface tests, built in code with known answers: analytic sphere volumes (HU with a
// smooth tanh falloff across the surface), hand-built cube and tetrahedron meshes, icospheres.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface::testing {

constexpr double pi = 3.14159265358979323846;

struct Sphere {
  glm::dvec3 centre;  // mm LPS
  double radius;      // mm
};

// Signed distance (mm) to the union of the spheres, negative inside.
inline double spheres_sdf(const std::vector<Sphere>& spheres, const glm::dvec3& p) {
  double d = 1e30;
  for (const auto& s : spheres) d = std::min(d, glm::length(p - s.centre) - s.radius);
  return d;
}

// HU = 1000 * tanh(-sdf / 3 mm): +1000 deep inside, -1000 outside, about 333 HU/mm across the surface, so
// the isovalue 0 HU lies on the true surface and int16 rounding moves it by < 0.002 mm.
inline Volume sphere_volume(const ImageGeometry& geometry, const std::vector<Sphere>& spheres) {
  Volume v;
  v.geometry = geometry;
  v.voxels.resize(static_cast<std::size_t>(geometry.voxel_count()));
  for (std::int64_t k = 0; k < geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < geometry.dims[0]; ++i) {
        const glm::dvec3 p = geometry.index_to_physical(glm::dvec3(i, j, k));
        v.at(i, j, k) = static_cast<std::int16_t>(std::lround(1000.0 * std::tanh(-spheres_sdf(spheres, p) / 3.0)));
      }
  return v;
}

// The thesis fixture: a 20 mm sphere in 1 mm voxels, centre off the voxel grid.
inline ImageGeometry sphere_geometry() {
  ImageGeometry g;
  g.dims = {52, 52, 52};
  g.spacing = {1.0, 1.0, 1.0};
  g.origin = {-25.0, -25.0, -25.0};
  return g;
}
inline Sphere unit_test_sphere() { return {{0.31, -0.17, 0.23}, 20.0}; }

// Axis-aligned cube [0, s]^3, 8 vertices and 12 outward CCW triangles.
inline TriMesh cube_mesh(double s = 1.0) {
  TriMesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back(s * glm::dvec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  // Faces as quads CCW seen from outside: -z, +z, -y, +y, -x, +x.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Tetrahedron (0,0,0), (a,0,0), (0,a,0), (0,0,a): volume a^3/6, area (3 + sqrt 3) a^2 / 2.
inline TriMesh tetrahedron_mesh(double a = 1.0) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {a, 0, 0}, {0, a, 0}, {0, 0, a}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// Icosphere: an icosahedron subdivided `levels` times, projected onto the sphere; outward CCW, closed.
inline TriMesh icosphere(const Sphere& s, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<glm::dvec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                               {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::int32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                                {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                                {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                                {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p = glm::normalize(p);
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      return mid[key] = static_cast<int>(v.size() - 1);
    };
    std::vector<std::array<std::int32_t, 3>> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  TriMesh m;
  for (const auto& p : v) m.vertices.push_back(s.centre + s.radius * p);
  m.triangles = f;
  return m;
}

inline TriMesh concatenate(const TriMesh& a, const TriMesh& b) {
  TriMesh m = a;
  const auto offset = static_cast<std::int32_t>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) m.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return m;
}

inline TriMesh flipped(TriMesh m) {
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

}  // namespace ivorybill::surface::testing
