#include "rig/bend_split.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "volume/grid_dijkstra.h"
#include "volume/voxel_neighbours.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

struct PieceGeometry {
  const ImageGeometry& g;
  volume::VoxelNeighbours nb;
  std::vector<double> step_mm;
  explicit PieceGeometry(const ImageGeometry& grid) : g(grid), nb(grid, volume::Connectivity::full26) {
    for (std::size_t n = 0; n < nb.size(); ++n) step_mm.push_back(nb.length_mm(n, grid.spacing));
  }
  dvec3 point(std::size_t v) const {
    const auto c = nb.ijk(v);
    return g.index_to_physical(dvec3(c[0], c[1], c[2]));
  }
};

// Geodesic distances (mm) inside the voxels whose piece is `id`, from `source`; `dist` is indexed like the grid
// and reset for the piece's voxels only.
void geodesic_from(const PieceGeometry& pg, const std::vector<std::size_t>& voxels, const std::vector<int>& piece,
                   int id, std::size_t source, std::vector<double>& dist) {
  for (std::size_t v : voxels) dist[v] = std::numeric_limits<double>::infinity();
  dist[source] = 0.0;
  volume::grid_dijkstra(pg.nb, dist, {source}, [&](std::size_t, double dv, std::size_t w, std::size_t n) {
    if (piece[w] != id) return false;
    const double d = dv + pg.step_mm[n];
    if (d >= dist[w]) return false;
    dist[w] = d;
    return true;
  });
}

std::size_t farthest(const std::vector<std::size_t>& voxels, const std::vector<double>& dist) {
  std::size_t best = voxels.front();
  for (std::size_t v : voxels)
    if (std::isfinite(dist[v]) && dist[v] > dist[best]) best = v;
  return best;
}

struct Turn {
  double deg = 0.0, at_mm = 0.0;
  dvec3 where{0.0};
};

// The sharpest turn of the centreline traced by slabs of geodesic distance `geo`, with arms of `min_arm_mm`.
Turn sharpest_turn(const PieceGeometry& pg, const std::vector<std::size_t>& voxels, const std::vector<double>& geo,
                   double slab_mm, double window_mm, double min_arm_mm) {
  double length = 0.0;
  for (std::size_t v : voxels)
    if (std::isfinite(geo[v])) length = std::max(length, geo[v]);
  const auto slabs = static_cast<std::size_t>(std::floor(length / slab_mm)) + 1;
  std::vector<dvec3> sum(slabs, dvec3(0.0));
  std::vector<double> count(slabs, 0.0);
  for (std::size_t v : voxels) {
    if (!std::isfinite(geo[v])) continue;
    const auto b = std::min(slabs - 1, static_cast<std::size_t>(geo[v] / slab_mm));
    sum[b] += pg.point(v);
    count[b] += 1.0;
  }
  std::vector<dvec3> centre(slabs, dvec3(0.0));
  std::vector<char> has(slabs, 0);
  for (std::size_t b = 0; b < slabs; ++b)
    if (count[b] > 0) centre[b] = sum[b] / count[b], has[b] = 1;
  const auto w = static_cast<std::ptrdiff_t>(std::max(1.0, std::round(window_mm / slab_mm)));
  Turn best;
  for (std::ptrdiff_t b = w; b + w < static_cast<std::ptrdiff_t>(slabs); ++b) {
    const double at = (static_cast<double>(b) + 0.5) * slab_mm;
    if (at < min_arm_mm || length - at < min_arm_mm) continue;
    if (!has[b] || !has[b - w] || !has[b + w]) continue;
    const dvec3 before = centre[b] - centre[b - w], after = centre[b + w] - centre[b];
    if (glm::length(before) < 1e-9 || glm::length(after) < 1e-9) continue;
    const double c = std::clamp(glm::dot(glm::normalize(before), glm::normalize(after)), -1.0, 1.0);
    const double deg = std::acos(c) * 180.0 / std::numbers::pi;
    if (deg > best.deg) best = {deg, at, centre[b]};
  }
  return best;
}

}  // namespace

std::vector<BendCut> split_at_bends(const ImageGeometry& grid, const std::vector<float>& dt,
                                    const std::vector<std::size_t>& voxels, int id, std::vector<int>& piece,
                                    int& next_id, const BendSplitOptions& o) {
  std::vector<BendCut> cuts;
  if (voxels.size() < 2) return cuts;
  const PieceGeometry pg(grid);
  const double min_spacing = std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  std::vector<double> dist(piece.size(), std::numeric_limits<double>::infinity());

  // Parts still to search: (id, voxels).
  std::vector<std::pair<int, std::vector<std::size_t>>> todo = {{id, voxels}};
  while (!todo.empty() && static_cast<int>(cuts.size()) < o.max_cuts) {
    auto [pid, vox] = std::move(todo.back());
    todo.pop_back();
    std::vector<float> half_width;
    half_width.reserve(vox.size());
    for (std::size_t v : vox) half_width.push_back(dt[v]);
    const std::size_t q = half_width.size() * 9 / 10;
    std::nth_element(half_width.begin(), half_width.begin() + static_cast<std::ptrdiff_t>(q), half_width.end());
    const double radius = half_width[q];
    if (radius < o.min_radius_voxels * min_spacing) continue;
    // Double sweep: from any voxel to the farthest, then from there: the far end of the chain.
    geodesic_from(pg, vox, piece, pid, vox.front(), dist);
    const std::size_t end = farthest(vox, dist);
    geodesic_from(pg, vox, piece, pid, end, dist);
    const double slab = std::max(min_spacing, 0.5 * radius);
    const Turn t = sharpest_turn(pg, vox, dist, slab, o.window_radii * radius, o.min_arm_radii * radius);
    if (t.deg < o.min_turn_deg) continue;
    const int before = next_id++;
    std::vector<std::size_t> near, far;
    for (std::size_t v : vox) {
      if (std::isfinite(dist[v]) && dist[v] < t.at_mm) {
        piece[v] = before;
        near.push_back(v);
      } else {
        far.push_back(v);
      }
    }
    cuts.push_back({pid, before, t.deg, t.where});
    todo.emplace_back(before, std::move(near));
    todo.emplace_back(pid, std::move(far));
  }
  return cuts;
}

}  // namespace ivorybill::rig
