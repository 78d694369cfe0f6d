// Triangle meshes as plain arrays (libigl style): #V by 3 vertex positions and #F by 3 vertex indices,
// counter-clockwise seen from outside (normals point out of the enclosed solid).
// Positions are in mm in the specimen frame (LPS) unless a function says otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill {

struct TriMesh {
  std::vector<glm::dvec3> vertices;                    // #V, mm LPS
  std::vector<std::array<std::int32_t, 3>> triangles;  // #F, indices into vertices

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
};

// "" when every triangle's indices name one of the mesh's vertices, else the first that does not
// ("triangle 0 has vertex index 99 (the mesh has 8 vertices)").
std::string vertex_index_problem(const TriMesh& mesh);

}  // namespace ivorybill
