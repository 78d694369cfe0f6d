#include "volume/thin_cortex_bone_mask.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/connected_components.h"
#include "volume/threshold_mask.h"

namespace ivorybill::volume {

std::string ThinCortexOptions::validate() const {
  if (!std::isfinite(core_hu) || !std::isfinite(low_hu)) return "core_hu and low_hu must be finite";
  if (low_hu >= core_hu) return fmt::format("low_hu = {} must be below core_hu = {}", low_hu, core_hu);
  return "";
}

std::int64_t drop_faint_beside_core(const Volume& hu, double core_hu, CoreHalo halo, LabelMap& mask) {
  const auto& g = hu.geometry;
  if (!g.same_grid(mask.geometry))
    throw InvalidInputError("drop_faint_beside_core: the mask is not on the volume's grid");
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  const std::int16_t core = static_cast<std::int16_t>(std::ceil(core_hu));
  // How many of the 26 neighbours of (i, j, k) pass test(linear index), counting up to `enough`.
  auto count_neighbours = [&](std::int64_t i, std::int64_t j, std::int64_t k, int enough, auto&& test) {
    int n = 0;
    for (std::int64_t dk = -1; dk <= 1; ++dk)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
        for (std::int64_t di = -1; di <= 1; ++di) {
          const std::int64_t a = i + di, b = j + dj, c = k + dk;
          if ((di || dj || dk) && a >= 0 && b >= 0 && c >= 0 && a < ni && b < nj && c < nk &&
              test(g.linear_index(a, b, c)) && ++n == enough)
            return n;
        }
    return n;
  };
  // The core voxels whose faint neighbours are halo: all of them, or those in a sheet of core (at least
  // kSheetNeighbours core voxels among their 26 neighbours; a digital surface's voxel has about eight, in any
  // orientation), so not the isolated spots and lines where a sub-voxel cortex just reaches the threshold.
  constexpr int kSheetNeighbours = 5;
  std::vector<std::uint8_t> halo_core(mask.voxels.size(), 0);
  for (std::int64_t k = 0; k < nk; ++k)
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        if (hu.voxels[g.linear_index(i, j, k)] < core) continue;
        const bool sheet = halo == CoreHalo::any_core ||
                           count_neighbours(i, j, k, kSheetNeighbours,
                                            [&](std::size_t u) { return hu.voxels[u] >= core; }) == kSheetNeighbours;
        if (sheet) halo_core[g.linear_index(i, j, k)] = 1;
      }
  std::int64_t dropped = 0;
  for (std::int64_t k = 0; k < nk; ++k)
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        const std::size_t v = g.linear_index(i, j, k);
        if (mask.voxels[v] && hu.voxels[v] < core &&
            count_neighbours(i, j, k, 1, [&](std::size_t u) { return halo_core[u] != 0; }) == 1)
          mask.voxels[v] = 0, ++dropped;
      }
  return dropped;
}

ThinCortexMask thin_cortex_bone_mask(const Volume& hu, const ThinCortexOptions& o, const ProgressCallback& progress) {
  if (const std::string e = o.validate(); !e.empty()) throw ConfigError("thin-cortex bone mask: " + e);
  LabelMap low = threshold_mask(hu, o.low_hu, std::nullopt, sub_progress(progress, 0.0, 0.2));
  const RunLabelling runs = label_runs(low, true, Connectivity::full26, sub_progress(progress, 0.2, 0.8));
  const auto& g = hu.geometry;
  // Components holding a core voxel.
  std::vector<std::uint8_t> has_core(runs.component_count, 0);
  ThinCortexMask out;
  const std::int16_t core = static_cast<std::int16_t>(std::ceil(o.core_hu));
  for (std::int64_t row = 0; row < runs.nj * runs.nk; ++row) {
    const std::int64_t j = row % runs.nj, k = row / runs.nj;
    for (std::int64_t q = runs.row_first[static_cast<std::size_t>(row)];
         q < runs.row_first[static_cast<std::size_t>(row) + 1]; ++q) {
      const auto& run = runs.runs[static_cast<std::size_t>(q)];
      const std::int16_t* v = hu.voxels.data() + g.linear_index(run.i0, j, k);
      for (std::int32_t i = 0; i < run.i1 - run.i0; ++i)
        if (v[i] >= core) {
          has_core[runs.component[static_cast<std::size_t>(q)]] = 1;
          ++out.core_voxels;
        }
    }
  }
  if (out.core_voxels == 0)
    throw InvalidInputError(fmt::format("thin-cortex bone mask: no voxel reaches core_hu = {} HU", o.core_hu));
  report_progress(progress, "thin-cortex bone mask", 0.9);
  out.mask.geometry = g;
  out.mask.voxels.assign(low.voxels.size(), 0);
  std::int64_t kept = 0;
  for (std::int64_t row = 0; row < runs.nj * runs.nk; ++row) {
    const std::int64_t j = row % runs.nj, k = row / runs.nj;
    for (std::int64_t q = runs.row_first[static_cast<std::size_t>(row)];
         q < runs.row_first[static_cast<std::size_t>(row) + 1]; ++q) {
      if (!has_core[runs.component[static_cast<std::size_t>(q)]]) continue;
      const auto& run = runs.runs[static_cast<std::size_t>(q)];
      std::fill_n(out.mask.voxels.begin() + static_cast<std::ptrdiff_t>(g.linear_index(run.i0, j, k)), run.i1 - run.i0,
                  1);
      kept += run.i1 - run.i0;
    }
  }
  if (o.drop_core_halo) {
    out.halo_voxels = drop_faint_beside_core(hu, o.core_hu, o.halo, out.mask);
    kept -= out.halo_voxels;
  }
  out.added_voxels = kept - out.core_voxels;
  report_progress(progress, "thin-cortex bone mask", 1.0);
  return out;
}

}  // namespace ivorybill::volume
