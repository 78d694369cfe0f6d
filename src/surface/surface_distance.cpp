#include "surface/surface_distance.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "core/error.h"

namespace ivorybill::surface {

nlohmann::json SurfaceDistanceStats::to_json() const {
  return {{"mean_mm", mean_mm},         {"p95_mm", p95_mm},         {"max_mm", max_mm},
          {"mean_voxels", mean_voxels}, {"p95_voxels", p95_voxels}, {"max_voxels", max_voxels},
          {"voxel_size_mm", voxel_size_mm}, {"samples", samples}};
}

double distance_voxel_size_mm(const ImageGeometry& g) { return std::cbrt(g.spacing.x * g.spacing.y * g.spacing.z); }

SurfaceDistanceStats distance_to_sdf(const TriMesh& mesh, const std::function<double(const glm::dvec3&)>& sdf_mm,
                                     double voxel_size_mm, int samples_per_triangle) {
  if (mesh.empty()) throw InvalidInputError("surface distance: the mesh has no triangles");
  if (!(voxel_size_mm > 0.0)) throw ConfigError(fmt::format("surface distance: voxel size {} mm must be > 0", voxel_size_mm));
  if (samples_per_triangle < 0)
    throw ConfigError(fmt::format("surface distance: samples_per_triangle {} must be >= 0", samples_per_triangle));

  // Fixed interior points: an R2 low-discrepancy sequence (Roberts 2018) folded into the triangle, so the
  // samples spread evenly and runs are reproducible.
  std::vector<glm::dvec3> barycentric;
  constexpr double g = 1.32471795724474602596;  // plastic number
  for (int s = 0; s < samples_per_triangle; ++s) {
    double u = std::fmod(0.5 + (s + 1) / g, 1.0), v = std::fmod(0.5 + (s + 1) / (g * g), 1.0);
    if (samples_per_triangle == 1) u = v = 1.0 / 3.0;
    if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
    barycentric.emplace_back(1.0 - u - v, u, v);
  }

  const std::size_t nf = mesh.triangles.size(), nv = mesh.vertices.size();
  std::vector<double> area(nf);
  std::vector<double> vertex_weight(nv, 0.0);
  double total_area = 0.0;
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    const glm::dvec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    area[f] = 0.5 * glm::length(glm::cross(b - a, c - a));
    total_area += area[f];
    for (int k = 0; k < 3; ++k) vertex_weight[t[k]] += area[f] / 3.0;
  }
  // Zero-area meshes (all triangles degenerate) still have a distance; weigh samples equally then.
  const bool equal = !(total_area > 0.0);

  // (distance, weight) samples: interior ones carry half of the area, the vertices the other half.
  const double interior_share = samples_per_triangle > 0 ? 0.5 : 0.0, vertex_share = 1.0 - interior_share;
  std::vector<std::pair<double, double>> samples(nv + nf * barycentric.size(), {-1.0, 0.0});
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v)
      if (vertex_weight[v] > 0.0 || equal)
        samples[v] = {std::abs(sdf_mm(mesh.vertices[v])), equal ? 1.0 : vertex_share * vertex_weight[v] / total_area};
  });
  if (!barycentric.empty())
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nf, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t f = r.begin(); f != r.end(); ++f) {
        const auto& t = mesh.triangles[f];
        const double w = equal ? 1.0 : interior_share * area[f] / total_area / barycentric.size();
        for (std::size_t s = 0; s < barycentric.size(); ++s) {
          const glm::dvec3 p = barycentric[s].x * mesh.vertices[t[0]] + barycentric[s].y * mesh.vertices[t[1]] +
                               barycentric[s].z * mesh.vertices[t[2]];
          samples[nv + f * barycentric.size() + s] = {std::abs(sdf_mm(p)), w};
        }
      }
    });
  // Unreferenced vertices were left at distance -1 with weight 0: drop them.
  samples.erase(std::remove_if(samples.begin(), samples.end(), [](const auto& s) { return s.first < 0.0; }),
                samples.end());
  for (const auto& s : samples)
    if (!std::isfinite(s.first)) throw InvalidInputError("surface distance: the signed distance function returned NaN or infinity");
  tbb::parallel_sort(samples.begin(), samples.end());

  SurfaceDistanceStats stats;
  stats.samples = samples.size();
  stats.voxel_size_mm = voxel_size_mm;
  double weight_sum = 0.0, weighted = 0.0;
  for (const auto& s : samples) weight_sum += s.second, weighted += s.first * s.second;
  stats.mean_mm = weighted / weight_sum;
  stats.max_mm = samples.back().first;
  double cumulative = 0.0;
  stats.p95_mm = samples.back().first;
  for (const auto& s : samples) {
    cumulative += s.second;
    if (cumulative >= 0.95 * weight_sum) {
      stats.p95_mm = s.first;
      break;
    }
  }
  stats.mean_voxels = stats.mean_mm / voxel_size_mm;
  stats.p95_voxels = stats.p95_mm / voxel_size_mm;
  stats.max_voxels = stats.max_mm / voxel_size_mm;
  return stats;
}

}  // namespace ivorybill::surface
