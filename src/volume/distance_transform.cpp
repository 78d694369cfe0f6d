#include "volume/distance_transform.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ivorybill::volume {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kGroup = 16;  // columns gathered together along j and k, so strided reads use whole cache lines

// 1-D squared distance transform of sampled function f (n samples, `step` mm apart) into d:
// d[q] = min_p (f[p] + ((q − p) step)²), the lower envelope of parabolas (Felzenszwalb & Huttenlocher 2012,
// alg. 1). Samples with f = inf are not sites; with end_sites, positions −1 and n are sites with f = 0.
// v, z are scratch of n + 2 and n + 3.
void edt_1d(const float* f, float* d, std::int64_t n, double step, bool end_sites, std::vector<std::int64_t>& v,
            std::vector<double>& z) {
  auto fv = [&](std::int64_t q) -> double { return (q < 0 || q >= n) ? 0.0 : f[q]; };
  auto inter = [&](std::int64_t q, std::int64_t p) {
    const double qs = static_cast<double>(q) * step, ps = static_cast<double>(p) * step;
    return ((fv(q) + qs * qs) - (fv(p) + ps * ps)) / (2 * (qs - ps));
  };
  std::int64_t k = -1;
  auto add_site = [&](std::int64_t q) {
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -INFINITY;
      z[1] = INFINITY;
      return;
    }
    double s = inter(q, v[k]);
    while (s <= z[k]) {
      --k;
      s = inter(q, v[k]);
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = INFINITY;
  };
  if (end_sites) add_site(-1);
  for (std::int64_t q = 0; q < n; ++q)
    if (f[q] != kInf) add_site(q);
  if (end_sites) add_site(n);
  if (k < 0) {
    std::fill(d, d + n, kInf);
    return;
  }
  std::int64_t j = 0;
  for (std::int64_t q = 0; q < n; ++q) {
    while (z[j + 1] < static_cast<double>(q) * step) ++j;
    const double dq = static_cast<double>(q - v[j]) * step;
    d[q] = static_cast<float>(dq * dq + fv(v[j]));
  }
}

}  // namespace

std::vector<float> squared_distance_mm2(const LabelMap& m, DistanceSites sites, const IndexBox& box, BeyondBox beyond,
                                        const ProgressCallback& progress) {
  const auto& g = m.geometry;
  const std::int64_t bi = box.hi[0] - box.lo[0], bj = box.hi[1] - box.lo[1], bk = box.hi[2] - box.lo[2];
  if (bi <= 0 || bj <= 0 || bk <= 0) return {};
  std::vector<float> d(static_cast<std::size_t>(bi * bj * bk));
  const bool sites_are_foreground = sites == DistanceSites::foreground;
  const bool end_sites = beyond == BeyondBox::sites;
  const double si = g.spacing[0], sj = g.spacing[1], sk = g.spacing[2];
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> float& { return d[(k * bj + j) * bi + i]; };

  // Along i: two sweeps of the distance in voxels to the nearest site of the row.
  constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::min();
  tbb::parallel_for(std::int64_t{0}, bk, [&](std::int64_t k) {
    for (std::int64_t j = 0; j < bj; ++j) {
      const std::uint8_t* p = m.voxels.data() + g.linear_index(box.lo[0], box.lo[1] + j, box.lo[2] + k);
      float* row = &at(0, j, k);
      std::int64_t last = end_sites ? -1 : kNone;
      for (std::int64_t i = 0; i < bi; ++i) {
        if ((p[i] != 0) == sites_are_foreground) last = i;
        row[i] = last == kNone ? kInf : static_cast<float>(i - last);
      }
      last = end_sites ? bi : kNone;
      for (std::int64_t i = bi - 1; i >= 0; --i) {
        if ((p[i] != 0) == sites_are_foreground) last = i;
        if (last != kNone) row[i] = std::min(row[i], static_cast<float>(last - i));
        if (row[i] != kInf) row[i] = static_cast<float>((row[i] * si) * (row[i] * si));
      }
    }
  });
  report_progress(progress, "distance transform", 0.33);

  // Along j (then k): gather kGroup neighbouring columns, transform each, scatter back.
  auto pass = [&](std::int64_t n, double step, std::int64_t outer_count, auto element) {
    tbb::parallel_for(std::int64_t{0}, outer_count, [&](std::int64_t outer) {
      std::vector<float> in(static_cast<std::size_t>(n * kGroup));
      std::vector<float> col(n), res(n);
      std::vector<std::int64_t> v(n + 2);
      std::vector<double> z(n + 3);
      for (std::int64_t i0 = 0; i0 < bi; i0 += kGroup) {
        const int w = static_cast<int>(std::min<std::int64_t>(kGroup, bi - i0));
        for (std::int64_t q = 0; q < n; ++q) {
          const float* src = &element(i0, q, outer);
          for (int c = 0; c < w; ++c) in[q * kGroup + c] = src[c];
        }
        for (int c = 0; c < w; ++c) {
          bool any = end_sites;
          for (std::int64_t q = 0; q < n; ++q) any |= (col[q] = in[q * kGroup + c]) != kInf;
          if (!any) continue;  // no site in this column: it stays inf
          edt_1d(col.data(), res.data(), n, step, end_sites, v, z);
          for (std::int64_t q = 0; q < n; ++q) in[q * kGroup + c] = res[q];
        }
        for (std::int64_t q = 0; q < n; ++q) {
          float* dst = &element(i0, q, outer);
          for (int c = 0; c < w; ++c) dst[c] = in[q * kGroup + c];
        }
      }
    });
  };
  pass(bj, sj, bk, [&](std::int64_t i, std::int64_t q, std::int64_t k) -> float& { return at(i, q, k); });
  report_progress(progress, "distance transform", 0.66);
  pass(bk, sk, bj, [&](std::int64_t i, std::int64_t q, std::int64_t j) -> float& { return at(i, j, q); });
  report_progress(progress, "distance transform", 1.0);
  return d;
}

std::vector<float> distance_to_background_mm(const LabelMap& mask, const ProgressCallback& progress) {
  IndexBox all;
  all.hi = mask.geometry.dims;
  std::vector<float> d = squared_distance_mm2(mask, DistanceSites::background, all, BeyondBox::sites, progress);
  tbb::parallel_for(std::size_t{0}, d.size(), [&](std::size_t v) { d[v] = std::sqrt(d[v]); });
  return d;
}

}  // namespace ivorybill::volume
