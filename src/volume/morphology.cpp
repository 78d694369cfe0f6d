#include "volume/morphology.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kGroup = 16;  // columns gathered together along j and k, so strided reads use whole cache lines

struct Box {
  std::array<std::int64_t, 3> lo{0, 0, 0}, hi{0, 0, 0};  // voxel index, hi exclusive
  std::int64_t size(int a) const { return hi[a] - lo[a]; }
  bool empty() const { return size(0) <= 0 || size(1) <= 0 || size(2) <= 0; }
};

void check_radius(double radius_mm, const char* what) {
  if (!std::isfinite(radius_mm) || radius_mm < 0)
    throw ConfigError(fmt::format("{}: radius is {} mm; it must be a finite length >= 0 mm", what, radius_mm));
}

// Bounding box of the nonzero voxels grown by `radius_mm` (+1 voxel) and clipped to the volume.
Box grown_bbox(const LabelMap& m, double radius_mm) {
  const auto& g = m.geometry;
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  using B = std::array<std::int64_t, 6>;
  const B none{ni, nj, nk, -1, -1, -1};
  const B b = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, nk), none,
      [&](const tbb::blocked_range<std::int64_t>& r, B acc) {
        for (std::int64_t k = r.begin(); k != r.end(); ++k)
          for (std::int64_t j = 0; j < nj; ++j) {
            const std::uint8_t* p = m.voxels.data() + (k * nj + j) * ni;
            std::int64_t first = 0, last = ni - 1;
            while (first < ni && p[first] == 0) ++first;
            if (first == ni) continue;
            while (p[last] == 0) --last;
            acc = {std::min(acc[0], first), std::min(acc[1], j), std::min(acc[2], k),
                   std::max(acc[3], last), std::max(acc[4], j), std::max(acc[5], k)};
          }
        return acc;
      },
      [](B a, const B& c) {
        return B{std::min(a[0], c[0]), std::min(a[1], c[1]), std::min(a[2], c[2]),
                 std::max(a[3], c[3]), std::max(a[4], c[4]), std::max(a[5], c[5])};
      });
  Box box;
  if (b[3] < 0) return box;  // empty mask
  for (int a = 0; a < 3; ++a) {
    const std::int64_t margin = static_cast<std::int64_t>(std::ceil(radius_mm / g.spacing[a])) + 1;
    box.lo[a] = std::max<std::int64_t>(0, b[a] - margin);
    box.hi[a] = std::min<std::int64_t>(g.dims[a], b[a + 3] + margin + 1);
  }
  return box;
}

// 1-D squared distance transform of sampled function f (n samples, `step` mm apart) into d:
// d[q] = min_p (f[p] + ((q − p) step)²). Lower envelope of parabolas (Felzenszwalb & Huttenlocher 2012, alg. 1);
// samples with f = inf are not sites. v, z are scratch of n and n + 1.
void edt_1d(const float* f, float* d, std::int64_t n, double step, std::vector<std::int64_t>& v, std::vector<double>& z) {
  std::int64_t k = -1;
  auto inter = [&](std::int64_t q, std::int64_t p) {
    const double qs = q * step, ps = p * step;
    return ((f[q] + qs * qs) - (f[p] + ps * ps)) / (2 * (qs - ps));
  };
  for (std::int64_t q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -INFINITY;
      z[1] = INFINITY;
      continue;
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
  }
  if (k < 0) {
    std::fill(d, d + n, kInf);
    return;
  }
  std::int64_t j = 0;
  for (std::int64_t q = 0; q < n; ++q) {
    while (z[j + 1] < q * step) ++j;
    const double dq = (q - v[j]) * step;
    d[q] = static_cast<float>(dq * dq + f[v[j]]);
  }
}

// Squared distance (mm²) from every voxel of `box` to the nearest site (voxel of the box whose mask value
// is nonzero when sites_are_foreground, zero otherwise). Box-local layout, i fastest.
std::vector<float> squared_distance(const LabelMap& m, bool sites_are_foreground, const Box& box,
                                    const ProgressCallback& progress) {
  const auto& g = m.geometry;
  const std::int64_t bi = box.size(0), bj = box.size(1), bk = box.size(2);
  std::vector<float> d(static_cast<std::size_t>(bi * bj * bk));
  const double si = g.spacing[0], sj = g.spacing[1], sk = g.spacing[2];
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) -> float& { return d[(k * bj + j) * bi + i]; };

  // Along i: two sweeps of the distance in voxels to the nearest site of the row.
  tbb::parallel_for(std::int64_t{0}, bk, [&](std::int64_t k) {
    for (std::int64_t j = 0; j < bj; ++j) {
      const std::uint8_t* p = m.voxels.data() + g.linear_index(box.lo[0], box.lo[1] + j, box.lo[2] + k);
      float* row = &at(0, j, k);
      std::int64_t last = -1;
      for (std::int64_t i = 0; i < bi; ++i) {
        if ((p[i] != 0) == sites_are_foreground) last = i;
        row[i] = last < 0 ? kInf : static_cast<float>(i - last);
      }
      last = -1;
      for (std::int64_t i = bi - 1; i >= 0; --i) {
        if ((p[i] != 0) == sites_are_foreground) last = i;
        if (last >= 0) row[i] = std::min(row[i], static_cast<float>(last - i));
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
      std::vector<std::int64_t> v(n);
      std::vector<double> z(n + 1);
      for (std::int64_t i0 = 0; i0 < bi; i0 += kGroup) {
        const int w = static_cast<int>(std::min<std::int64_t>(kGroup, bi - i0));
        for (std::int64_t q = 0; q < n; ++q) {
          const float* src = &element(i0, q, outer);
          for (int c = 0; c < w; ++c) in[q * kGroup + c] = src[c];
        }
        for (int c = 0; c < w; ++c) {
          bool any = false;
          for (std::int64_t q = 0; q < n; ++q) any |= (col[q] = in[q * kGroup + c]) != kInf;
          if (!any) continue;  // no site in this column: it stays inf
          edt_1d(col.data(), res.data(), n, step, v, z);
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

// Dilation (keep = d²_foreground <= r²) or erosion (keep = inside and d²_background > r²).
LabelMap morph(const LabelMap& m, double radius_mm, bool dilate, const ProgressCallback& progress) {
  LabelMap out;
  out.geometry = m.geometry;
  out.voxels.assign(m.voxels.size(), 0);
  const Box box = grown_bbox(m, radius_mm);
  if (box.empty()) return out;
  const std::vector<float> d = squared_distance(m, dilate, box, progress);
  // A hair above r² so voxels exactly at the radius (e.g. r = 2 × spacing) count as inside the ball.
  const float r2 = static_cast<float>(radius_mm * radius_mm * (1 + 1e-6));
  const auto& g = m.geometry;
  const std::int64_t bi = box.size(0), bj = box.size(1);
  tbb::parallel_for(std::int64_t{0}, box.size(2), [&](std::int64_t k) {
    for (std::int64_t j = 0; j < bj; ++j) {
      const std::size_t base = g.linear_index(box.lo[0], box.lo[1] + j, box.lo[2] + k);
      const float* row = d.data() + (k * bj + j) * bi;
      for (std::int64_t i = 0; i < bi; ++i)
        out.voxels[base + i] = dilate ? row[i] <= r2 : (m.voxels[base + i] != 0 && row[i] > r2);
    }
  });
  return out;
}

LabelMap binary_copy(const LabelMap& m) {
  LabelMap out = m;
  for (auto& v : out.voxels) v = v != 0;
  return out;
}

}  // namespace

LabelMap dilate_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress) {
  check_radius(radius_mm, "dilate_mask");
  return radius_mm == 0 ? binary_copy(mask) : morph(mask, radius_mm, true, progress);
}

LabelMap erode_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress) {
  check_radius(radius_mm, "erode_mask");
  return radius_mm == 0 ? binary_copy(mask) : morph(mask, radius_mm, false, progress);
}

LabelMap open_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress) {
  check_radius(radius_mm, "open_mask");
  if (radius_mm == 0) return binary_copy(mask);
  return morph(morph(mask, radius_mm, false, sub_progress(progress, 0, 0.5)), radius_mm, true,
               sub_progress(progress, 0.5, 1));
}

LabelMap close_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress) {
  check_radius(radius_mm, "close_mask");
  if (radius_mm == 0) return binary_copy(mask);
  return morph(morph(mask, radius_mm, true, sub_progress(progress, 0, 0.5)), radius_mm, false,
               sub_progress(progress, 0.5, 1));
}

}  // namespace ivorybill::volume
