#include "phantom/bone_landmarks.h"

#include <map>

namespace ivorybill::phantom {

std::vector<std::pair<std::string, glm::dvec3>> bone_landmarks(const Phantom& ph, double min_hu) {
  const auto& g = ph.bones.geometry;
  auto point = [&](std::size_t v) {
    const auto n = static_cast<std::int64_t>(v);
    return g.index_to_physical(glm::dvec3(n % g.dims[0], (n / g.dims[0]) % g.dims[1], n / (g.dims[0] * g.dims[1])));
  };
  std::map<int, std::pair<glm::dvec3, double>> centroid;
  for (std::size_t v = 0; v < ph.bones.voxels.size(); ++v)
    if (const int id = ph.bones.voxels[v]) centroid[id].first += point(v), centroid[id].second += 1.0;
  std::map<int, std::pair<double, glm::dvec3>> nearest;
  for (auto& [id, c] : centroid) c.first /= c.second, nearest[id] = {1e300, c.first};
  for (std::size_t v = 0; v < ph.bones.voxels.size(); ++v)
    if (const int id = ph.bones.voxels[v]; id && ph.ct.voxels[v] >= min_hu) {
      const glm::dvec3 p = point(v);
      if (const double d = glm::length(p - centroid[id].first); d < nearest[id].first) nearest[id] = {d, p};
    }
  std::vector<std::pair<std::string, glm::dvec3>> marks;
  for (const auto& b : ph.truth["bones"])
    if (const auto it = nearest.find(b["id"].get<int>()); it != nearest.end() && it->second.first < 1e300)
      marks.emplace_back(b["name"].get<std::string>(), it->second.second);
  return marks;
}

}  // namespace ivorybill::phantom
