#include "surface/asymmetry_regions.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::surface {
namespace {

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

}  // namespace

std::string AsymmetryRegionOptions::validate() const {
  if (!(threshold_voxels > 0.0) || !std::isfinite(threshold_voxels))
    return fmt::format("asymmetry threshold_voxels {} must be > 0", threshold_voxels);
  if (!(min_area_voxels >= 0.0) || !std::isfinite(min_area_voxels))
    return fmt::format("asymmetry min_area_voxels {} must be >= 0", min_area_voxels);
  if (max_regions < 0) return fmt::format("asymmetry max_regions {} must be >= 0", max_regions);
  return "";
}

nlohmann::json AsymmetryRegion::to_json(double voxel_mm) const {
  return {{"vertices", vertices},
          {"area_mm2", area_mm2},
          {"centroid_mm", {centroid_mm.x, centroid_mm.y, centroid_mm.z}},
          {"side", side_mm > 0.0 ? "positive (left)" : "negative (right)"},
          {"side_mm", side_mm},
          {"mean_mm", mean_mm},
          {"max_mm", max_mm},
          {"max_voxels", max_mm / voxel_mm}};
}

nlohmann::json AsymmetrySummary::to_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : regions) list.push_back(r.to_json(voxel_size_mm));
  return {{"threshold_mm", threshold_mm},
          {"threshold_voxels", threshold_mm / voxel_size_mm},
          {"vertices", vertices},
          {"vertices_beyond", vertices_beyond},
          {"vertex_fraction_beyond", vertex_fraction_beyond},
          {"area_fraction_beyond", area_fraction_beyond},
          {"region_count", region_count},
          {"regions", list}};
}

AsymmetrySummary asymmetry_regions(const TriMesh& mesh, const std::vector<double>& distance_mm, const Plane& plane,
                                   double voxel_size_mm, const AsymmetryRegionOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("asymmetry regions: " + e);
  if (!(voxel_size_mm > 0.0))
    throw ConfigError(fmt::format("asymmetry regions: voxel_size_mm {} must be > 0", voxel_size_mm));
  const std::size_t nv = mesh.vertices.size();
  if (distance_mm.size() != nv)
    throw InvalidInputError(fmt::format("asymmetry regions: {} distances for {} vertices (one per vertex expected)",
                                        distance_mm.size(), nv));
  AsymmetrySummary s;
  s.voxel_size_mm = voxel_size_mm;
  s.threshold_mm = options.threshold_voxels * voxel_size_mm;
  s.vertices = nv;
  if (nv == 0) return s;

  std::vector<double> area(nv, 0.0);
  for (const auto& t : mesh.triangles) {
    for (auto i : t)
      if (i < 0 || static_cast<std::size_t>(i) >= nv)
        throw InvalidInputError(fmt::format("asymmetry regions: vertex index {} out of range ({} vertices)", i, nv));
    const glm::dvec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const double third = glm::length(glm::cross(b - a, c - a)) / 6.0;
    for (auto i : t) area[i] += third;
  }
  std::vector<char> beyond(nv, 0);
  double total_area = 0.0, beyond_area = 0.0;
  for (std::size_t v = 0; v < nv; ++v) {
    beyond[v] = distance_mm[v] > s.threshold_mm;
    total_area += area[v];
    if (beyond[v]) ++s.vertices_beyond, beyond_area += area[v];
  }
  s.vertex_fraction_beyond = static_cast<double>(s.vertices_beyond) / static_cast<double>(nv);
  s.area_fraction_beyond = total_area > 0.0 ? beyond_area / total_area : 0.0;

  // Union-find over the edges whose both ends disagree.
  std::vector<std::size_t> parent(nv);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::size_t>(t[k]), b = static_cast<std::size_t>(t[(k + 1) % 3]);
      if (beyond[a] && beyond[b]) parent[find_root(parent, a)] = find_root(parent, b);
    }
  std::vector<std::size_t> region_of(nv, static_cast<std::size_t>(-1));
  std::vector<AsymmetryRegion> all;
  std::vector<double> weighted_distance;
  for (std::size_t v = 0; v < nv; ++v) {
    if (!beyond[v]) continue;
    const std::size_t root = find_root(parent, v);
    if (region_of[root] == static_cast<std::size_t>(-1)) {
      region_of[root] = all.size();
      all.emplace_back();
      weighted_distance.push_back(0.0);
    }
    const std::size_t r = region_of[root];
    AsymmetryRegion& g = all[r];
    ++g.vertices;
    g.area_mm2 += area[v];
    g.centroid_mm += area[v] * mesh.vertices[v];
    weighted_distance[r] += area[v] * distance_mm[v];
    g.max_mm = std::max(g.max_mm, distance_mm[v]);
  }
  for (std::size_t r = 0; r < all.size(); ++r) {
    AsymmetryRegion& g = all[r];
    if (g.area_mm2 > 0.0) {
      g.centroid_mm /= g.area_mm2;
      g.mean_mm = weighted_distance[r] / g.area_mm2;
    } else {  // vertices of degenerate triangles only: never listed (no area), counted
      g.mean_mm = g.max_mm;
    }
    g.side_mm = plane.signed_distance(g.centroid_mm);
  }
  s.region_count = all.size();
  const double min_area = options.min_area_voxels * voxel_size_mm * voxel_size_mm;
  std::sort(all.begin(), all.end(),
            [](const AsymmetryRegion& a, const AsymmetryRegion& b) { return a.area_mm2 > b.area_mm2; });
  for (const auto& g : all) {
    if (static_cast<int>(s.regions.size()) >= options.max_regions || g.area_mm2 < min_area || !(g.area_mm2 > 0.0))
      break;
    s.regions.push_back(g);
  }
  return s;
}

}  // namespace ivorybill::surface
