#include "rig/pneumatic_cavities.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::rig {

std::string PneumaticCavityOptions::validate() const {
  auto bad = [](double v, double lo, double hi) { return !std::isfinite(v) || v < lo || v > hi; };
  if (bad(air_hu, -1100, 3071)) return fmt::format("air_hu = {} is outside [-1100, 3071] HU", air_hu);
  if (bad(wall_hu, -1100, 3071)) return fmt::format("wall_hu = {} is outside [-1100, 3071] HU", wall_hu);
  if (wall_hu <= air_hu) return fmt::format("wall_hu = {} HU must lie above air_hu = {} HU", wall_hu, air_hu);
  if (bad(min_cavity_mm3, 0, 1e9)) return fmt::format("min_cavity_mm3 = {} is outside [0, 1e9] mm3", min_cavity_mm3);
  if (bad(max_cavity_mm3, min_cavity_mm3, 1e12))
    return fmt::format("max_cavity_mm3 = {} is outside [min_cavity_mm3 = {}, 1e12] mm3", max_cavity_mm3,
                       min_cavity_mm3);
  if (wall_voxels < 1 || wall_voxels > 5) return fmt::format("wall_voxels = {} is outside [1, 5]", wall_voxels);
  if (wall_search_voxels < 0 || wall_search_voxels > 10)
    return fmt::format("wall_search_voxels = {} is outside [0, 10]", wall_search_voxels);
  return "";
}

nlohmann::json PneumaticCavityResult::to_json() const {
  return {{"interior_air_components", interior_air_components},
          {"cavities_filled", cavities_filled},
          {"rejected_flesh_wall", rejected_flesh_wall},
          {"added_voxels", added_voxels},
          {"added_mm3", added_mm3}};
}

PneumaticCavityResult fill_pneumatic_cavities(const Volume& hu, const LabelMap& bone_mask,
                                              const PneumaticCavityOptions& o) {
  if (const std::string e = o.validate(); !e.empty()) throw ConfigError("pneumatic cavities: " + e);
  const ImageGeometry& g = hu.geometry;
  if (bone_mask.geometry.dims != g.dims || bone_mask.voxels.size() != hu.voxels.size() ||
      hu.voxels.size() != static_cast<std::size_t>(g.voxel_count()))
    throw InvalidInputError(
        fmt::format("pneumatic cavities: the bone mask ({}x{}x{}) and the HU volume ({}x{}x{}) differ in size",
                    bone_mask.geometry.dims[0], bone_mask.geometry.dims[1], bone_mask.geometry.dims[2], g.dims[0],
                    g.dims[1], g.dims[2]));
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  const double voxel_mm3 = g.voxel_volume_mm3();
  PneumaticCavityResult r;
  r.mask = bone_mask;
  const std::size_t n = hu.voxels.size();
  std::vector<int> comp(n, -1);
  std::vector<std::size_t> queue, shell, outer;
  std::vector<std::uint8_t> mark(n, 0);  // 1: in the current shell
  std::vector<std::int16_t> wall;
  int next = 0;
  for (std::size_t v0 = 0; v0 < n; ++v0) {
    if (comp[v0] >= 0 || !(hu.voxels[v0] < o.air_hu)) continue;
    const int c = next++;
    comp[v0] = c;
    queue.assign(1, v0);
    bool border = false;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const auto s = static_cast<std::int64_t>(queue[q]);
      const std::int64_t i = s % ni, j = (s / ni) % nj, k = s / (ni * nj);
      border |= i == 0 || j == 0 || k == 0 || i == ni - 1 || j == nj - 1 || k == nk - 1;
      const std::int64_t nbr[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k},
                                      {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
      for (const auto& a : nbr) {
        if (a[0] < 0 || a[1] < 0 || a[2] < 0 || a[0] >= ni || a[1] >= nj || a[2] >= nk) continue;
        const std::size_t w = g.linear_index(a[0], a[1], a[2]);
        if (comp[w] < 0 && hu.voxels[w] < o.air_hu) {
          comp[w] = c;
          queue.push_back(w);
        }
      }
    }
    if (border) continue;
    ++r.interior_air_components;
    const double mm3 = static_cast<double>(queue.size()) * voxel_mm3;
    if (mm3 < o.min_cavity_mm3 || mm3 > o.max_cavity_mm3) continue;
    // The wall: 26-neighbours outside the component; bone nearby: a mask voxel within wall_search_voxels.
    shell.clear();
    wall.clear();
    bool bone_near = false;
    const int reach = std::max({1, o.wall_search_voxels, o.wall_voxels});
    outer.clear();
    for (const std::size_t v : queue) {
      const auto s = static_cast<std::int64_t>(v);
      const std::int64_t i = s % ni, j = (s / ni) % nj, k = s / (ni * nj);
      for (std::int64_t dk = -reach; dk <= reach; ++dk)
        for (std::int64_t dj = -reach; dj <= reach; ++dj)
          for (std::int64_t di = -reach; di <= reach; ++di) {
            const std::int64_t a = i + di, b = j + dj, cc = k + dk;
            if (a < 0 || b < 0 || cc < 0 || a >= ni || b >= nj || cc >= nk) continue;
            const std::size_t w = g.linear_index(a, b, cc);
            if (comp[w] == c) continue;
            if (bone_mask.voxels[w] && std::max({std::abs(di), std::abs(dj), std::abs(dk)}) <= o.wall_search_voxels)
              bone_near = true;
            const std::int64_t cheb = std::max({std::abs(di), std::abs(dj), std::abs(dk)});
            if (cheb > 1) {
              // Beyond the first layer, only wall-bright voxels up to wall_voxels out (the cortex's blurred
              // outer half, which the thin-cortex mask keeps in patches).
              if (!mark[w] && cheb <= o.wall_voxels && hu.voxels[w] > o.wall_hu) mark[w] = 2, outer.push_back(w);
              continue;
            }
            if (mark[w] == 1) continue;
            mark[w] = 1;
            shell.push_back(w);
            wall.push_back(hu.voxels[w]);
          }
    }
    for (const std::size_t w : shell) mark[w] = 0;
    for (const std::size_t w : outer) mark[w] = 0;
    std::nth_element(wall.begin(), wall.begin() + static_cast<std::ptrdiff_t>(wall.size() / 2), wall.end());
    const double median = wall.empty() ? -1e9 : wall[wall.size() / 2];
    if (!bone_near || !(median > o.wall_hu)) {
      ++r.rejected_flesh_wall;
      continue;
    }
    ++r.cavities_filled;
    for (const std::size_t v : queue)
      if (!r.mask.voxels[v]) r.mask.voxels[v] = 1, ++r.added_voxels;
    for (const std::size_t w : shell)
      if (!r.mask.voxels[w]) r.mask.voxels[w] = 1, ++r.added_voxels;
    for (const std::size_t w : outer)
      if (!r.mask.voxels[w]) r.mask.voxels[w] = 1, ++r.added_voxels;
  }
  r.added_mm3 = static_cast<double>(r.added_voxels) * voxel_mm3;
  return r;
}

}  // namespace ivorybill::rig
