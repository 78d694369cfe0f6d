#include "volume/window.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

int fixed_axis(SliceAxis axis) { return axis == SliceAxis::axial ? 2 : axis == SliceAxis::coronal ? 1 : 0; }

void check_index(const ImageGeometry& g, SliceAxis axis, std::int64_t index, const char* what) {
  const std::int64_t n = g.dims[fixed_axis(axis)];
  if (g.voxel_count() == 0) throw InvalidInputError(fmt::format("{}: the image has no voxels", what));
  if (index < 0 || index >= n)
    throw InvalidInputError(fmt::format("{}: {} slice index {} is outside the image (0 … {})", what,
                                        slice_axis_name(axis), index, n - 1));
}

// Calls f(pixel, linear voxel index) for every pixel of the slice in the documented layout.
template <class F>
void for_each_slice_pixel(const ImageGeometry& g, SliceAxis axis, std::int64_t index, F&& f) {
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  std::size_t p = 0;
  switch (axis) {
    case SliceAxis::axial:
      for (std::int64_t j = 0; j < nj; ++j)
        for (std::int64_t i = 0; i < ni; ++i) f(p++, g.linear_index(i, j, index));
      break;
    case SliceAxis::coronal:
      for (std::int64_t k = nk - 1; k >= 0; --k)
        for (std::int64_t i = 0; i < ni; ++i) f(p++, g.linear_index(i, index, k));
      break;
    case SliceAxis::sagittal:
      for (std::int64_t k = nk - 1; k >= 0; --k)
        for (std::int64_t j = 0; j < nj; ++j) f(p++, g.linear_index(index, j, k));
      break;
  }
}

}  // namespace

const char* slice_axis_name(SliceAxis axis) {
  switch (axis) {
    case SliceAxis::axial: return "axial";
    case SliceAxis::coronal: return "coronal";
    case SliceAxis::sagittal: return "sagittal";
  }
  return "unknown";
}

std::string WindowOptions::validate() const {
  if (!std::isfinite(level_hu)) return fmt::format("level_hu is {}; it must be a finite HU value", level_hu);
  if (!std::isfinite(width_hu) || width_hu <= 0)
    return fmt::format("width_hu is {}; it must be a finite HU span > 0", width_hu);
  return "";
}

Slice8 slice_layout(const ImageGeometry& g, SliceAxis axis) {
  Slice8 s;
  const int x_axis = axis == SliceAxis::sagittal ? 1 : 0;
  const int y_axis = axis == SliceAxis::axial ? 1 : 2;
  s.width = static_cast<int>(g.dims[x_axis]);
  s.height = static_cast<int>(g.dims[y_axis]);
  s.spacing_x_mm = g.spacing[x_axis];
  s.spacing_y_mm = g.spacing[y_axis];
  return s;
}

Slice8 window_slice(const Volume& volume, SliceAxis axis, std::int64_t index, const WindowOptions& options) {
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("window: " + why);
  check_index(volume.geometry, axis, index, "window");
  Slice8 s = slice_layout(volume.geometry, axis);
  s.pixels.resize(static_cast<std::size_t>(s.width) * s.height);
  // A 65536-entry table: one multiply per HU value instead of per pixel, and exact WL ± WW/2 clamping.
  std::vector<std::uint8_t> table(65536);
  const double low = options.level_hu - options.width_hu / 2;
  for (int hu = -32768; hu <= 32767; ++hu) {
    const double t = (hu - low) / options.width_hu * 255.0;
    table[hu + 32768] = static_cast<std::uint8_t>(std::clamp(std::lround(t), 0L, 255L));
  }
  for_each_slice_pixel(volume.geometry, axis, index,
                       [&](std::size_t p, std::size_t v) { s.pixels[p] = table[volume.voxels[v] + 32768]; });
  return s;
}

std::vector<std::uint8_t> extract_label_slice(const LabelMap& labels, SliceAxis axis, std::int64_t index) {
  check_index(labels.geometry, axis, index, "extract_label_slice");
  const Slice8 layout = slice_layout(labels.geometry, axis);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(layout.width) * layout.height);
  for_each_slice_pixel(labels.geometry, axis, index, [&](std::size_t p, std::size_t v) { out[p] = labels.voxels[v]; });
  return out;
}

}  // namespace ivorybill::volume
