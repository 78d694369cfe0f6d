#include "core/label_boxes.h"

#include <algorithm>
#include <limits>

namespace ivorybill {

std::array<VoxelBox, 256> label_boxes(const LabelMap& labels) {
  constexpr std::int64_t none = std::numeric_limits<std::int64_t>::max();
  std::array<VoxelBox, 256> box;
  for (auto& b : box) b.lo = {none, none, none}, b.hi = {-1, -1, -1};
  const auto& g = labels.geometry;
  std::size_t n = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i, ++n) {
        VoxelBox& b = box[labels.voxels[n]];
        const std::int64_t at[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], at[a]), b.hi[a] = std::max(b.hi[a], at[a]);
      }
  return box;
}

}  // namespace ivorybill
