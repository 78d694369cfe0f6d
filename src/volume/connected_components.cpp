#include "volume/connected_components.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/union_find.h"

namespace ivorybill::volume {
namespace {

constexpr std::uint64_t kOnes = 0x0101010101010101ull;
constexpr std::uint64_t kHighs = 0x8080808080808080ull;

std::uint64_t load8(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, 8);
  return w;
}

// First i >= from with p[i] != 0 (or n), skipping all-zero 8-byte words.
std::int64_t next_nonzero(const std::uint8_t* p, std::int64_t from, std::int64_t n) {
  std::int64_t i = from;
  while (i + 8 <= n && load8(p + i) == 0) i += 8;
  while (i < n && p[i] == 0) ++i;
  return i;
}

// First i >= from with p[i] == 0 (or n), skipping 8-byte words without a zero byte.
std::int64_t next_zero(const std::uint8_t* p, std::int64_t from, std::int64_t n) {
  std::int64_t i = from;
  while (i + 8 <= n) {
    const std::uint64_t w = load8(p + i);
    if (((w - kOnes) & ~w & kHighs) != 0) break;  // some byte is zero
    i += 8;
  }
  while (i < n && p[i] != 0) ++i;
  return i;
}

// Joins the overlapping runs of two rows; `reach` is 0 for face neighbours (runs must share an i) and 1
// when diagonal neighbours count (runs may be one voxel apart along i).
void join_rows(const RunLabelling& l, std::int64_t row_a, std::int64_t row_b, int reach, const UnionFind& uf) {
  std::int64_t a = l.row_first[row_a], a_end = l.row_first[row_a + 1];
  std::int64_t b = l.row_first[row_b], b_end = l.row_first[row_b + 1];
  while (a < a_end && b < b_end) {
    const VoxelRun& ra = l.runs[a];
    const VoxelRun& rb = l.runs[b];
    if (ra.i0 < rb.i1 + reach && rb.i0 < ra.i1 + reach)
      uf.concurrent_unite(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b));
    // Advance the run that ends first; the other may still overlap the next run.
    if (ra.i1 < rb.i1)
      ++a;
    else
      ++b;
  }
}

}  // namespace

RunLabelling label_runs(const LabelMap& mask, bool foreground, Connectivity connectivity,
                        const ProgressCallback& progress) {
  const auto& g = mask.geometry;
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  if (g.voxel_count() == 0 || static_cast<std::int64_t>(mask.voxels.size()) != g.voxel_count())
    throw InvalidInputError("label_runs: the mask has no voxels (or fewer than its dimensions say)");
  if (ni > std::numeric_limits<std::int32_t>::max() - 1)
    throw InvalidInputError(fmt::format("label_runs: {} voxels along i is more than a run can index", ni));

  RunLabelling l;
  l.ni = ni;
  l.nj = nj;
  l.nk = nk;
  // Pass 1, per slice in parallel: the runs of each row.
  std::vector<std::vector<VoxelRun>> slice_runs(static_cast<std::size_t>(nk));
  std::vector<std::int64_t> row_count(static_cast<std::size_t>(nj * nk));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nk), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k) {
      std::vector<VoxelRun>& out = slice_runs[k];
      for (std::int64_t j = 0; j < nj; ++j) {
        const std::uint8_t* p = mask.voxels.data() + (k * nj + j) * ni;
        const std::size_t before = out.size();
        std::int64_t i = 0;
        while (i < ni) {
          const std::int64_t start = foreground ? next_nonzero(p, i, ni) : next_zero(p, i, ni);
          if (start >= ni) break;
          const std::int64_t end = foreground ? next_zero(p, start, ni) : next_nonzero(p, start, ni);
          out.push_back({static_cast<std::int32_t>(start), static_cast<std::int32_t>(end)});
          i = end;
        }
        row_count[k * nj + j] = static_cast<std::int64_t>(out.size() - before);
      }
    }
  });
  report_progress(progress, "connected components: runs", 0.5);

  l.row_first.assign(static_cast<std::size_t>(nj * nk + 1), 0);
  for (std::int64_t row = 0; row < nj * nk; ++row) l.row_first[row + 1] = l.row_first[row] + row_count[row];
  const std::int64_t total = l.row_first.back();
  if (total >= std::numeric_limits<std::uint32_t>::max())
    throw ResourceError(fmt::format("label_runs: {} runs are more than the labelling can index", total));
  l.runs.resize(static_cast<std::size_t>(total));
  tbb::parallel_for(std::int64_t{0}, nk, [&](std::int64_t k) {
    std::copy(slice_runs[k].begin(), slice_runs[k].end(), l.runs.begin() + l.row_first[k * nj]);
    std::vector<VoxelRun>().swap(slice_runs[k]);
  });

  // Pass 2, per slice in parallel: join runs with the rows before them in the same slice and in the slice
  // below. Rows after are covered by their own pass, so every neighbouring pair is visited once. Runs are
  // joined with the lock-free union-find (parent <= index), so concurrent slices need no locks.
  UnionFind uf(static_cast<std::size_t>(total));
  const bool full = connectivity == Connectivity::full26;
  const int reach = full ? 1 : 0;
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nk), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k) {
      for (std::int64_t j = 0; j < nj; ++j) {
        const std::int64_t row = k * nj + j;
        if (l.row_first[row] == l.row_first[row + 1]) continue;
        if (j > 0) join_rows(l, row, row - 1, reach, uf);
        if (k > 0) {
          const std::int64_t below = row - nj;
          join_rows(l, row, below, reach, uf);
          if (full && j > 0) join_rows(l, row, below - 1, reach, uf);
          if (full && j + 1 < nj) join_rows(l, row, below + 1, reach, uf);
        }
      }
    }
  });
  report_progress(progress, "connected components: joins", 0.9);

  // Components numbered in the order of their first runs, i.e. of their first voxels in linear order.
  l.component = std::move(uf).set_numbers(l.component_count);
  report_progress(progress, "connected components", 1.0);
  return l;
}

std::vector<std::int32_t> voxel_components(const RunLabelling& l) {
  std::vector<std::int32_t> out(static_cast<std::size_t>(l.ni * l.nj * l.nk), -1);
  tbb::parallel_for(std::int64_t{0}, l.nk, [&](std::int64_t k) {
    for (std::int64_t row = k * l.nj; row < (k + 1) * l.nj; ++row)
      for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r) {
        const VoxelRun& run = l.runs[r];
        std::fill_n(out.begin() + row * l.ni + run.i0, run.i1 - run.i0, static_cast<std::int32_t>(l.component[r]));
      }
  });
  return out;
}

std::vector<std::int64_t> component_voxel_counts(const RunLabelling& l) {
  std::vector<std::int64_t> out(l.component_count, 0);
  for (std::size_t r = 0; r < l.runs.size(); ++r) out[l.component[r]] += l.runs[r].i1 - l.runs[r].i0;
  return out;
}

std::vector<std::uint8_t> border_components(const RunLabelling& l) {
  std::vector<std::uint8_t> out(l.component_count, 0);
  for (std::int64_t row = 0; row < l.nj * l.nk; ++row) {
    const std::int64_t j = row % l.nj, k = row / l.nj;
    const bool border_row = j == 0 || j == l.nj - 1 || k == 0 || k == l.nk - 1;
    for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r)
      if (border_row || l.runs[r].i0 == 0 || l.runs[r].i1 == l.ni) out[l.component[r]] = 1;
  }
  return out;
}

void paint_components(const RunLabelling& l, const std::vector<std::uint8_t>& wanted, std::uint8_t value,
                      std::vector<std::uint8_t>& out) {
  tbb::parallel_for(std::int64_t{0}, l.nk, [&](std::int64_t k) {
    for (std::int64_t row = k * l.nj; row < (k + 1) * l.nj; ++row)
      for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r)
        if (wanted[l.component[r]])
          std::fill_n(out.begin() + row * l.ni + l.runs[r].i0, l.runs[r].i1 - l.runs[r].i0, value);
  });
}

std::vector<std::vector<std::size_t>> component_voxels(const RunLabelling& l, const std::vector<std::uint8_t>& wanted) {
  std::vector<std::vector<std::size_t>> out(l.component_count);
  for (std::int64_t row = 0; row < l.nj * l.nk; ++row)
    for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r) {
      const std::uint32_t c = l.component[r];
      if (!wanted[c]) continue;
      for (std::int64_t i = l.runs[r].i0; i < l.runs[r].i1; ++i)
        out[c].push_back(static_cast<std::size_t>(row * l.ni + i));
    }
  return out;
}

namespace {

struct Accumulator {
  std::int64_t voxels = 0;
  double sum_i = 0, sum_j = 0, sum_k = 0;
  std::array<std::int64_t, 3> lo{std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
                                 std::numeric_limits<std::int64_t>::max()};
  std::array<std::int64_t, 3> hi{-1, -1, -1};
};

// Per-component statistics in component order (index = component number).
std::vector<ComponentStats> stats_of(const RunLabelling& l, const ImageGeometry& g) {
  std::vector<Accumulator> acc(l.component_count);
  for (std::int64_t row = 0; row < l.nj * l.nk; ++row) {
    const std::int64_t j = row % l.nj, k = row / l.nj;
    for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r) {
      const VoxelRun& run = l.runs[r];
      Accumulator& a = acc[l.component[r]];
      const std::int64_t len = run.i1 - run.i0;
      a.voxels += len;
      a.sum_i += 0.5 * static_cast<double>(len) * static_cast<double>(run.i0 + run.i1 - 1);
      a.sum_j += static_cast<double>(len * j);
      a.sum_k += static_cast<double>(len * k);
      a.lo = {std::min<std::int64_t>(a.lo[0], run.i0), std::min(a.lo[1], j), std::min(a.lo[2], k)};
      a.hi = {std::max<std::int64_t>(a.hi[0], run.i1 - 1), std::max(a.hi[1], j), std::max(a.hi[2], k)};
    }
  }
  std::vector<ComponentStats> out(acc.size());
  for (std::size_t c = 0; c < acc.size(); ++c) {
    const Accumulator& a = acc[c];
    ComponentStats& s = out[c];
    s.voxel_count = a.voxels;
    s.volume_mm3 = static_cast<double>(a.voxels) * g.voxel_volume_mm3();
    s.bbox_min = a.lo;
    s.bbox_max = a.hi;
    const double n = static_cast<double>(a.voxels);
    s.centroid_mm = g.index_to_physical(glm::dvec3(a.sum_i / n, a.sum_j / n, a.sum_k / n));
  }
  return out;
}

void sort_largest_first(std::vector<ComponentStats>& c) {
  std::stable_sort(c.begin(), c.end(),
                   [](const ComponentStats& a, const ComponentStats& b) { return a.voxel_count > b.voxel_count; });
}

}  // namespace

std::vector<ComponentStats> component_stats(const LabelMap& mask, const ProgressCallback& progress) {
  const RunLabelling l = label_runs(mask, true, Connectivity::full26, progress);
  std::vector<ComponentStats> c = stats_of(l, mask.geometry);
  sort_largest_first(c);
  return c;
}

IslandRemoval remove_small_components(LabelMap& mask, double min_volume_mm3, const ProgressCallback& progress) {
  if (!std::isfinite(min_volume_mm3) || min_volume_mm3 < 0)
    throw ConfigError(fmt::format("remove_small_components: min_volume_mm3 is {}; it must be a finite volume >= 0 mm³",
                                  min_volume_mm3));
  const RunLabelling l = label_runs(mask, true, Connectivity::full26, sub_progress(progress, 0, 0.8));
  if (l.component_count == 0)
    throw InvalidInputError(
        "remove_small_components: the mask is empty (no nonzero voxel): nothing to keep; check the threshold");
  std::vector<ComponentStats> stats = stats_of(l, mask.geometry);

  IslandRemoval result;
  result.min_volume_mm3 = min_volume_mm3;
  std::vector<std::uint8_t> drop(stats.size(), 0);
  for (std::size_t c = 0; c < stats.size(); ++c) {
    ComponentStats& s = stats[c];
    s.kept = s.volume_mm3 >= min_volume_mm3;
    drop[c] = !s.kept;
    (s.kept ? result.kept : result.removed) += 1;
    (s.kept ? result.kept_mm3 : result.removed_mm3) += s.volume_mm3;
  }
  if (result.removed > 0) {
    const std::int64_t ni = mask.geometry.dims[0];
    tbb::parallel_for(std::int64_t{0}, l.nk, [&](std::int64_t k) {
      for (std::int64_t row = k * l.nj; row < (k + 1) * l.nj; ++row)
        for (std::int64_t r = l.row_first[row]; r < l.row_first[row + 1]; ++r)
          if (drop[l.component[r]]) {
            const VoxelRun& run = l.runs[r];
            std::memset(mask.voxels.data() + row * ni + run.i0, 0, static_cast<std::size_t>(run.i1 - run.i0));
          }
    });
  }
  sort_largest_first(stats);
  result.components = std::move(stats);
  report_progress(progress, "remove small components", 1.0);
  return result;
}

nlohmann::json ComponentStats::to_json() const {
  return {{"voxel_count", voxel_count},
          {"volume_mm3", volume_mm3},
          {"bbox_min_ijk", bbox_min},
          {"bbox_max_ijk", bbox_max},
          {"centroid_mm_lps", {centroid_mm.x, centroid_mm.y, centroid_mm.z}},
          {"kept", kept}};
}

nlohmann::json IslandRemoval::to_json() const {
  constexpr std::size_t kListedRemoved = 10;
  nlohmann::json kept_list = nlohmann::json::array(), removed_list = nlohmann::json::array();
  for (const ComponentStats& c : components) {
    if (c.kept)
      kept_list.push_back(c.to_json());
    else if (removed_list.size() < kListedRemoved)
      removed_list.push_back(c.to_json());
  }
  return {{"min_volume_mm3", min_volume_mm3},
          {"kept", kept},
          {"removed", removed},
          {"kept_mm3", kept_mm3},
          {"removed_mm3", removed_mm3},
          {"kept_components", kept_list},
          {"largest_removed_components", removed_list}};
}

}  // namespace ivorybill::volume
