#include "rig/pneumatic_cavities.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/connected_components.h"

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

namespace {

// A cavity's wall: its 26-neighbours outside it (`shell`, with their HU in `hu_of_shell`), and beyond them out
// to wall_voxels the voxels brighter than wall_hu (`outer`, a cortex straddling two voxels); `bone_near`
// when a bone-mask voxel lies within wall_search_voxels (Chebyshev distance) of the cavity.
struct CavityWall {
  std::vector<std::size_t> shell, outer;
  std::vector<std::int16_t> hu_of_shell;
  bool bone_near = false;
};

// `mark` is all kUnmarked on entry and on return; while it runs it tells the cavity's own voxels from its wall's
// (a whole-volume component index would cost four bytes a voxel, the largest array of the bone_mask stage).
CavityWall cavity_wall(const Volume& hu, const LabelMap& bone_mask, const std::vector<std::size_t>& cavity,
                       const PneumaticCavityOptions& o, std::vector<std::uint8_t>& mark) {
  const ImageGeometry& g = hu.geometry;
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  enum : std::uint8_t { kUnmarked = 0, kShell = 1, kOuter = 2, kCavity = 3 };
  for (const std::size_t v : cavity) mark[v] = kCavity;
  CavityWall w;
  const int reach = std::max({1, o.wall_search_voxels, o.wall_voxels});
  for (const std::size_t v : cavity) {
    const auto s = static_cast<std::int64_t>(v);
    const std::int64_t i = s % ni, j = (s / ni) % nj, k = s / (ni * nj);
    for (std::int64_t dk = -reach; dk <= reach; ++dk)
      for (std::int64_t dj = -reach; dj <= reach; ++dj)
        for (std::int64_t di = -reach; di <= reach; ++di) {
          const std::int64_t a = i + di, b = j + dj, cc = k + dk;
          if (a < 0 || b < 0 || cc < 0 || a >= ni || b >= nj || cc >= nk) continue;
          const std::size_t q = g.linear_index(a, b, cc);
          if (mark[q] == kCavity) continue;
          const std::int64_t cheb = std::max({std::abs(di), std::abs(dj), std::abs(dk)});
          if (bone_mask.voxels[q] && cheb <= o.wall_search_voxels) w.bone_near = true;
          if (cheb > 1) {
            // Beyond the first layer, only wall-bright voxels up to wall_voxels out (the cortex's blurred
            // outer half, which the thin-cortex mask keeps in patches).
            if (mark[q] == kUnmarked && cheb <= o.wall_voxels && hu.voxels[q] > o.wall_hu)
              mark[q] = kOuter, w.outer.push_back(q);
            continue;
          }
          if (mark[q] == kShell) continue;
          mark[q] = kShell;
          w.shell.push_back(q);
          w.hu_of_shell.push_back(hu.voxels[q]);
        }
  }
  for (const std::size_t q : w.shell) mark[q] = kUnmarked;
  for (const std::size_t q : w.outer) mark[q] = kUnmarked;
  for (const std::size_t v : cavity) mark[v] = kUnmarked;
  return w;
}

}  // namespace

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
  const double voxel_mm3 = g.voxel_volume_mm3();
  PneumaticCavityResult r;
  r.mask = bone_mask;
  if (hu.voxels.empty()) return r;
  // Interior air: 6-connected components of voxels below air_hu that do not reach the volume's border.
  LabelMap air;
  air.geometry = g;
  air.voxels.resize(hu.voxels.size());
  for (std::size_t v = 0; v < hu.voxels.size(); ++v) air.voxels[v] = hu.voxels[v] < o.air_hu;
  const volume::RunLabelling runs = volume::label_runs(air, true, volume::Connectivity::faces6);
  std::vector<std::uint8_t>().swap(air.voxels);
  const std::vector<std::uint8_t> open = volume::border_components(runs);
  const std::vector<std::int64_t> size = volume::component_voxel_counts(runs);
  std::vector<std::uint8_t> sized(size.size(), 0);  // interior air of a bone cavity's size
  for (std::size_t c = 0; c < size.size(); ++c) {
    if (open[c]) continue;
    ++r.interior_air_components;
    const double mm3 = static_cast<double>(size[c]) * voxel_mm3;
    sized[c] = mm3 >= o.min_cavity_mm3 && mm3 <= o.max_cavity_mm3;
  }
  const std::vector<std::vector<std::size_t>> cavities = volume::component_voxels(runs, sized);
  std::vector<std::uint8_t> mark(hu.voxels.size(), 0);
  auto add = [&](std::size_t v) {
    if (!r.mask.voxels[v]) r.mask.voxels[v] = 1, ++r.added_voxels;
  };
  for (std::size_t c = 0; c < cavities.size(); ++c) {
    if (!sized[c]) continue;
    CavityWall wall = cavity_wall(hu, bone_mask, cavities[c], o, mark);
    auto& w = wall.hu_of_shell;
    std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2), w.end());
    const double median = w.empty() ? -1e9 : w[w.size() / 2];
    if (!wall.bone_near || !(median > o.wall_hu)) {
      ++r.rejected_flesh_wall;
      continue;
    }
    ++r.cavities_filled;
    for (const std::size_t v : cavities[c]) add(v);
    for (const std::size_t v : wall.shell) add(v);
    for (const std::size_t v : wall.outer) add(v);
  }
  r.added_mm3 = static_cast<double>(r.added_voxels) * voxel_mm3;
  return r;
}

}  // namespace ivorybill::rig
