#include "fem/tet_boundary.h"

#include <algorithm>
#include <map>
#include <set>

namespace ivorybill::fem {

std::vector<std::array<std::int32_t, 3>> boundary_triangles(const FemModel& m) {
  // The faces of a positive tetrahedron (0 1 2 3) seen from outside: each opposite a node, wound so that its
  // normal points away from that node.
  static constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::map<std::array<std::int32_t, 3>, std::pair<int, std::array<std::int32_t, 3>>> faces;
  for (const Tet4& t : m.tets)
    for (const auto& f : kFaces) {
      const std::array<std::int32_t, 3> wound{t[static_cast<std::size_t>(f[0])], t[static_cast<std::size_t>(f[1])],
                                              t[static_cast<std::size_t>(f[2])]};
      std::array<std::int32_t, 3> key = wound;
      std::sort(key.begin(), key.end());
      auto& [count, face] = faces[key];
      ++count;
      face = wound;
    }
  std::vector<std::array<std::int32_t, 3>> out;
  for (const auto& [key, entry] : faces)
    if (entry.first == 1) out.push_back(entry.second);
  return out;
}

std::vector<std::int32_t> boundary_nodes(const FemModel& m) {
  std::set<std::int32_t> nodes;
  for (const auto& f : boundary_triangles(m)) nodes.insert(f.begin(), f.end());
  return {nodes.begin(), nodes.end()};
}

}  // namespace ivorybill::fem
