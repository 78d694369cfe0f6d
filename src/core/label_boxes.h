// The bounding box of each label of a label map, in voxel indices, from one pass over its voxels.
#pragma once

#include <array>
#include <cstdint>

#include "core/image.h"

namespace ivorybill {

struct VoxelBox {
  std::array<std::int64_t, 3> lo{0, 0, 0}, hi{-1, -1, -1};  // inclusive; hi < lo: the label is absent
  bool empty() const { return hi[0] < lo[0]; }
};

// Indexed by label value (0, the background, included).
std::array<VoxelBox, 256> label_boxes(const LabelMap& labels);

}  // namespace ivorybill
