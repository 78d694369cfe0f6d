#include "core/tri_mesh.h"

#include <fmt/format.h>

namespace ivorybill {

std::string vertex_index_problem(const TriMesh& mesh) {
  const auto n = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (const std::int32_t v : mesh.triangles[t])
      if (v < 0 || v >= n) return fmt::format("triangle {} has vertex index {} (the mesh has {} vertices)", t, v, n);
  return "";
}

}  // namespace ivorybill
