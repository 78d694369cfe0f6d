// Cropping images to a region of interest: a specimen fills a fraction of the scan field, so masks and
// the fields surfaces are extracted from are kept only over the specimen's bounding box (plus a margin).
// The cropped image keeps its physical placement: its origin is the physical point of the box's first
// voxel, so positions in mm (LPS) are unchanged.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "core/image.h"

namespace ivorybill::volume {

struct IndexBox {
  std::array<std::int64_t, 3> lo{0, 0, 0};  // first voxel, inclusive
  std::array<std::int64_t, 3> hi{0, 0, 0};  // last voxel + 1
  std::int64_t voxel_count() const { return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }
};

// The bounding box of the non-zero voxels, grown by `margin` voxels and clipped to the image; nullopt
// when the mask is empty.
std::optional<IndexBox> nonzero_bounds(const LabelMap& mask, std::int64_t margin);

// The box expressed on another grid of the same geometry (identity when the grids match); for a
// cropped mask, the box that selects the same voxels in the full-size volume.
IndexBox box_in(const ImageGeometry& full, const ImageGeometry& cropped);

template <class T>
Image<T> crop(const Image<T>& image, const IndexBox& box) {
  Image<T> out;
  const auto& g = image.geometry;
  out.geometry = g;
  out.geometry.dims = {box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]};
  out.geometry.origin = g.index_to_physical(glm::dvec3(box.lo[0], box.lo[1], box.lo[2]));
  out.voxels.resize(static_cast<std::size_t>(out.geometry.voxel_count()));
  const std::int64_t row = out.geometry.dims[0];
  std::size_t n = 0;
  for (std::int64_t k = box.lo[2]; k < box.hi[2]; ++k)
    for (std::int64_t j = box.lo[1]; j < box.hi[1]; ++j, n += row) {
      const T* src = image.voxels.data() + g.linear_index(box.lo[0], j, k);
      std::copy(src, src + row, out.voxels.begin() + static_cast<std::ptrdiff_t>(n));
    }
  return out;
}

}  // namespace ivorybill::volume
