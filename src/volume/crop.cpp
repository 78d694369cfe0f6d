#include "volume/crop.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>

namespace ivorybill::volume {

std::optional<IndexBox> nonzero_bounds(const LabelMap& mask, std::int64_t margin) {
  const auto& d = mask.geometry.dims;
  struct Box {
    std::array<std::int64_t, 3> lo{INT64_MAX, INT64_MAX, INT64_MAX}, hi{-1, -1, -1};
  };
  Box b = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, d[2]), Box{},
      [&](const tbb::blocked_range<std::int64_t>& r, Box acc) {
        for (std::int64_t k = r.begin(); k != r.end(); ++k)
          for (std::int64_t j = 0; j < d[1]; ++j) {
            const std::uint8_t* row = mask.voxels.data() + mask.geometry.linear_index(0, j, k);
            const std::uint8_t* first = std::find_if(row, row + d[0], [](std::uint8_t v) { return v != 0; });
            if (first == row + d[0]) continue;
            const std::uint8_t* last = std::find_if(std::make_reverse_iterator(row + d[0]),
                                                    std::make_reverse_iterator(row), [](std::uint8_t v) { return v != 0; })
                                           .base() - 1;
            acc.lo = {std::min(acc.lo[0], first - row), std::min(acc.lo[1], j), std::min(acc.lo[2], k)};
            acc.hi = {std::max(acc.hi[0], last - row), std::max(acc.hi[1], j), std::max(acc.hi[2], k)};
          }
        return acc;
      },
      [](Box a, const Box& c) {
        for (int i = 0; i < 3; ++i) {
          a.lo[i] = std::min(a.lo[i], c.lo[i]);
          a.hi[i] = std::max(a.hi[i], c.hi[i]);
        }
        return a;
      });
  if (b.hi[0] < 0) return std::nullopt;
  IndexBox box;
  for (int i = 0; i < 3; ++i) {
    box.lo[i] = std::max<std::int64_t>(0, b.lo[i] - margin);
    box.hi[i] = std::min<std::int64_t>(d[i], b.hi[i] + 1 + margin);
  }
  return box;
}

IndexBox box_in(const ImageGeometry& full, const ImageGeometry& cropped) {
  glm::dvec3 first = full.physical_to_index(cropped.origin);
  IndexBox box;
  for (int i = 0; i < 3; ++i) {
    box.lo[i] = static_cast<std::int64_t>(std::llround(first[i]));
    box.hi[i] = box.lo[i] + cropped.dims[i];
  }
  return box;
}

}  // namespace ivorybill::volume
