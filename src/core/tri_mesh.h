// Triangle meshes as plain arrays (libigl style): #V by 3 vertex positions and #F by 3 vertex indices,
// counter-clockwise seen from outside (normals point out of the enclosed solid).
// Positions are in mm in the specimen frame (LPS) unless a function says otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill {

struct TriMesh {
  std::vector<glm::dvec3> vertices;                  // #V, mm LPS
  std::vector<std::array<std::int32_t, 3>> triangles;  // #F, indices into vertices

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
};

}  // namespace ivorybill
