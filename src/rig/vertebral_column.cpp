#include "rig/vertebral_column.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "volume/grid_dijkstra.h"
#include "volume/voxel_neighbours.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Best split of y[0, n) into `k` constant pieces (k = 2 or 3) of at least `min_len` each, least squares:
// the k - 1 boundaries (index of each later piece's first element); empty when n is too short.
std::vector<int> best_split(const std::vector<double>& y, int k, int min_len) {
  const int n = static_cast<int>(y.size());
  if (n < k * min_len) return {};
  std::vector<double> s(static_cast<std::size_t>(n) + 1, 0.0), s2(s);
  for (int i = 0; i < n; ++i) {
    s[static_cast<std::size_t>(i) + 1] = s[static_cast<std::size_t>(i)] + y[static_cast<std::size_t>(i)];
    s2[static_cast<std::size_t>(i) + 1] =
        s2[static_cast<std::size_t>(i)] + y[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(i)];
  }
  const auto cost = [&](int a, int b) {  // squared deviation of y[a, b) from its mean
    const double m = s[static_cast<std::size_t>(b)] - s[static_cast<std::size_t>(a)];
    return (s2[static_cast<std::size_t>(b)] - s2[static_cast<std::size_t>(a)]) - m * m / (b - a);
  };
  double best = std::numeric_limits<double>::infinity();
  std::vector<int> out;
  if (k == 2) {
    for (int b = min_len; b <= n - min_len; ++b)
      if (const double c = cost(0, b) + cost(b, n); c < best) best = c, out = {b};
  } else {
    for (int b1 = min_len; b1 <= n - 2 * min_len; ++b1)
      for (int b2 = b1 + min_len; b2 <= n - min_len; ++b2)
        if (const double c = cost(0, b1) + cost(b1, b2) + cost(b2, n); c < best) best = c, out = {b1, b2};
  }
  return out;
}

}  // namespace

ColumnLevels column_levels(const LabelMap& labels, std::uint8_t label, const dvec3& anterior, const dvec3& lateral,
                           double step_mm) {
  const ImageGeometry& g = labels.geometry;
  ColumnLevels out;
  out.step_mm = step_mm > 0.0 ? step_mm : std::cbrt(g.voxel_volume_mm3());
  // The piece's bounding box: distances are kept for it alone.
  std::array<std::int64_t, 3> lo{g.dims[0], g.dims[1], g.dims[2]}, hi{-1, -1, -1};
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        if (labels.voxels[g.linear_index(i, j, k)] == label) {
          const std::array<std::int64_t, 3> c{i, j, k};
          for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
        }
  if (hi[0] < 0) throw InvalidInputError(fmt::format("vertebral column: no voxel has label {}", label));
  const std::int64_t ni = hi[0] - lo[0] + 1, nj = hi[1] - lo[1] + 1, nk = hi[2] - lo[2] + 1;
  const auto local = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::size_t>(((k - lo[2]) * nj + (j - lo[1])) * ni + (i - lo[0]));
  };
  const auto point = [&](std::size_t v) {
    const auto s = static_cast<std::int64_t>(v);
    return g.index_to_physical(dvec3(s % ni + lo[0], (s / ni) % nj + lo[1], s / (ni * nj) + lo[2]));
  };
  std::vector<float> dist(static_cast<std::size_t>(ni * nj * nk), -1.0f);  // -1: not in the piece
  std::size_t tip = 0;
  double tip_a = -std::numeric_limits<double>::infinity();
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        if (labels.voxels[g.linear_index(i, j, k)] == label) {
          const std::size_t v = local(i, j, k);
          dist[v] = std::numeric_limits<float>::infinity();
          if (const double a = glm::dot(point(v), anterior); a > tip_a) tip_a = a, tip = v;
        }
  // Dijkstra from the tip over the box's grid, 26-neighbour steps of their physical length.
  const volume::VoxelNeighbours nb(std::array<std::int64_t, 3>{ni, nj, nk}, volume::Connectivity::full26);
  std::array<float, 26> step_length{};
  for (std::size_t n = 0; n < nb.size(); ++n) {
    const volume::NeighbourOffset& o = nb.offset(n);
    step_length[n] = static_cast<float>(glm::length(g.direction * (dvec3(o.di, o.dj, o.dk) * g.spacing)));
  }
  dist[tip] = 0.0f;
  volume::grid_dijkstra(nb, dist, {tip}, [&](std::size_t, float d, std::size_t w, std::size_t n) {
    const float nd = d + step_length[n];
    if (!(dist[w] > nd)) return false;
    dist[w] = nd;
    return true;
  });
  const double lateral_spacing = glm::length(glm::transpose(g.direction) * lateral * g.spacing);
  std::vector<double> lmin, lmax;
  for (std::size_t v = 0; v < dist.size(); ++v) {
    if (dist[v] < 0.0f) continue;
    const auto s = static_cast<std::int64_t>(v);
    out.voxel_index.push_back(g.linear_index(s % ni + lo[0], (s / ni) % nj + lo[1], s / (ni * nj) + lo[2]));
    if (!std::isfinite(dist[v])) {
      out.level_of.push_back(-1);
      continue;
    }
    const auto level = static_cast<std::size_t>(dist[v] / out.step_mm);
    if (level >= out.voxels.size()) {
      out.voxels.resize(level + 1, 0);
      out.centre.resize(level + 1, dvec3(0.0));
      lmin.resize(level + 1, std::numeric_limits<double>::infinity());
      lmax.resize(level + 1, -std::numeric_limits<double>::infinity());
    }
    const dvec3 p = point(v);
    ++out.voxels[level];
    out.centre[level] += p;
    lmin[level] = std::min(lmin[level], glm::dot(p, lateral));
    lmax[level] = std::max(lmax[level], glm::dot(p, lateral));
    out.level_of.push_back(static_cast<int>(level));
  }
  const std::size_t n = out.voxels.size();
  out.arc_mm.resize(n);
  out.width_mm.assign(n, 0.0);
  for (std::size_t l = 0; l < n; ++l) {
    out.arc_mm[l] = (static_cast<double>(l) + 0.5) * out.step_mm;
    if (out.voxels[l] == 0) continue;
    out.centre[l] /= static_cast<double>(out.voxels[l]);
    out.width_mm[l] = lmax[l] - lmin[l] + lateral_spacing;
  }
  return out;
}

ColumnPartition partition_column(ColumnLevels levels, const ColumnPartitionOptions& o) {
  ColumnPartition out;
  out.levels = std::move(levels);
  const ColumnLevels& lv = out.levels;
  std::vector<int> idx;  // levels holding voxels
  for (std::size_t l = 0; l < lv.voxels.size(); ++l)
    if (lv.voxels[l] > 0) idx.push_back(static_cast<int>(l));
  // The rounded ends narrow to a point: trim them (runs below 0.6 of the median width) before fitting.
  std::vector<double> w;
  for (int l : idx) w.push_back(lv.width_mm[static_cast<std::size_t>(l)]);
  const double med = median(w);
  std::size_t a = 0, b = idx.size();
  while (a < b && w[a] < 0.6 * med) ++a;
  while (b > a && w[b - 1] < 0.6 * med) --b;
  std::vector<double> y;
  for (std::size_t i = a; i < b; ++i) y.push_back(std::log(w[i]));
  const auto segment_width = [&](std::size_t from, std::size_t to) {
    return median(std::vector<double>(w.begin() + static_cast<std::ptrdiff_t>(a + from),
                                      w.begin() + static_cast<std::ptrdiff_t>(a + to)));
  };
  // The least-squares cut falls mid-ramp where the level sets fan out into a wider part (a plate's level sets
  // are circles about where the column enters it): move it back to the ramp's first level, the first after
  // the narrow part's band (its median width + 15 %, beyond the voxel staircase).
  const auto to_ramp_start = [&](int cut, std::size_t narrow_from, double narrow_width) {
    std::size_t c = static_cast<std::size_t>(cut);
    while (c > narrow_from + 1 && w[a + c - 1] > 1.15 * narrow_width) --c;
    return static_cast<int>(c);
  };
  const auto level_at = [&](int i) { return idx[a + static_cast<std::size_t>(i)]; };
  bool neck = o.find_neck, synsacrum = o.find_synsacrum;
  std::vector<std::string> rejected;
  while (neck || synsacrum) {
    const std::vector<int> cut = best_split(y, neck && synsacrum ? 3 : 2, o.min_levels);
    if (cut.empty()) {
      rejected.push_back(fmt::format("the profile has too few levels ({}) to split", y.size()));
      break;
    }
    // Pieces: [0, c0), [c0, c1), [c1, n) for three; [0, c0), [c0, n) for two.
    const std::size_t c0 = static_cast<std::size_t>(cut[0]);
    const std::size_t c1 = cut.size() > 1 ? static_cast<std::size_t>(cut[1]) : y.size();
    const double w0 = segment_width(0, c0), w1 = segment_width(c0, c1), w2 = segment_width(c1, y.size());
    bool again = false;
    if (neck && synsacrum) {
      // The thorax is a part of its own, not the widening into the synsacrum (the level sets fanning out into
      // a plate): its 10th and 90th percentile widths within min_width_ratio of each other.
      std::vector<double> mid(w.begin() + static_cast<std::ptrdiff_t>(a + c0),
                              w.begin() + static_cast<std::ptrdiff_t>(a + c1));
      std::sort(mid.begin(), mid.end());
      const double p10 = mid[mid.size() / 10], p90 = mid[mid.size() - 1 - mid.size() / 10];
      if (p90 > o.min_width_ratio * p10) {
        rejected.push_back(
            fmt::format("no narrower neck (the part before the synsacrum widens from {:.1f} to {:.1f} mm: "
                        "the column enters the synsacrum)",
                        p10, p90));
        neck = false;
        continue;
      }
      const bool neck_ok = w1 >= o.min_width_ratio * w0, syn_ok = w2 >= o.min_width_ratio * w1;
      if (neck_ok && syn_ok) {
        out.neck_end = level_at(to_ramp_start(cut[0], 0, w0)),
        out.synsacrum_begin = level_at(to_ramp_start(cut[1], c0, w1));
        out.neck_width_mm = w0, out.thorax_width_mm = w1, out.synsacrum_width_mm = w2;
        break;
      }
      // One boundary failed: fit the other alone.
      if (!neck_ok) rejected.push_back(fmt::format("no narrower neck ({:.1f} vs {:.1f} mm)", w0, w1)), neck = false;
      if (!syn_ok)
        rejected.push_back(fmt::format("no wider synsacrum ({:.1f} vs {:.1f} mm)", w2, w1)), synsacrum = false;
      again = true;
    } else if (neck) {
      if (w1 >= o.min_width_ratio * w0)
        out.neck_end = level_at(to_ramp_start(cut[0], 0, w0)), out.neck_width_mm = w0, out.thorax_width_mm = w1;
      else
        rejected.push_back(fmt::format("no narrower neck ({:.1f} vs {:.1f} mm)", w0, w1));
    } else {
      if (w1 >= o.min_width_ratio * w0)
        out.synsacrum_begin = level_at(to_ramp_start(cut[0], 0, w0)), out.thorax_width_mm = w0,
        out.synsacrum_width_mm = w1;
      else
        rejected.push_back(fmt::format("no wider synsacrum ({:.1f} vs {:.1f} mm)", w1, w0));
    }
    if (!again) break;
  }
  std::vector<std::string> found;
  if (out.neck_end >= 0)
    found.push_back(fmt::format("neck {:.1f} mm wide to {:.0f} mm from the anterior tip", out.neck_width_mm,
                                lv.arc_mm[static_cast<std::size_t>(out.neck_end)] - 0.5 * lv.step_mm));
  if (out.thorax_width_mm > 0.0) found.push_back(fmt::format("thorax {:.1f} mm wide", out.thorax_width_mm));
  if (out.synsacrum_begin >= 0)
    found.push_back(fmt::format("synsacrum {:.1f} mm wide from {:.0f} mm", out.synsacrum_width_mm,
                                lv.arc_mm[static_cast<std::size_t>(out.synsacrum_begin)] - 0.5 * lv.step_mm));
  found.insert(found.end(), rejected.begin(), rejected.end());
  out.evidence = fmt::format("width profile along the column ({} levels of {:.2f} mm): {}", idx.size(), lv.step_mm,
                             fmt::join(found, "; "));
  return out;
}

}  // namespace ivorybill::rig
