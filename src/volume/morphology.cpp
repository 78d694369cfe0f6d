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
#include "volume/distance_transform.h"

namespace ivorybill::volume {
namespace {

using Box = IndexBox;
std::int64_t box_size(const Box& b, int a) { return b.hi[a] - b.lo[a]; }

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
                   std::max(acc[3], last),  std::max(acc[4], j), std::max(acc[5], k)};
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

// Dilation (keep = d²_foreground <= r²) or erosion (keep = inside and d²_background > r²).
LabelMap morph(const LabelMap& m, double radius_mm, bool dilate, const ProgressCallback& progress) {
  LabelMap out;
  out.geometry = m.geometry;
  out.voxels.assign(m.voxels.size(), 0);
  const Box box = grown_bbox(m, radius_mm);
  if (box_size(box, 0) <= 0 || box_size(box, 1) <= 0 || box_size(box, 2) <= 0) return out;
  const std::vector<float> d = squared_distance_mm2(m, dilate ? DistanceSites::foreground : DistanceSites::background,
                                                    box, BeyondBox::no_sites, progress);
  // A hair above r² so voxels exactly at the radius (e.g. r = 2 × spacing) count as inside the ball.
  const float r2 = static_cast<float>(radius_mm * radius_mm * (1 + 1e-6));
  const auto& g = m.geometry;
  const std::int64_t bi = box_size(box, 0), bj = box_size(box, 1);
  tbb::parallel_for(std::int64_t{0}, box_size(box, 2), [&](std::int64_t k) {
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
