#include "volume/surface_field.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {

namespace {

void edit(const Volume& hu, const LabelMap& final_mask, double threshold_hu, double inside_hu, double outside_hu,
          Volume& out) {
  if (!(std::isfinite(threshold_hu) && std::isfinite(inside_hu) && std::isfinite(outside_hu)) ||
      !(outside_hu < threshold_hu && threshold_hu < inside_hu))
    throw ConfigError(fmt::format(
        "surface_field: need outside_hu < threshold_hu < inside_hu, got {:g} < {:g} < {:g}", outside_hu, threshold_hu,
        inside_hu));
  if (!hu.geometry.same_grid(final_mask.geometry) || hu.voxels.size() != final_mask.voxels.size())
    throw InvalidInputError(fmt::format(
        "surface_field: the mask ({}×{}×{}) is not on the grid of the HU volume ({}×{}×{})",
        final_mask.geometry.dims[0], final_mask.geometry.dims[1], final_mask.geometry.dims[2], hu.geometry.dims[0],
        hu.geometry.dims[1], hu.geometry.dims[2]));
  // Integer HU: HU >= t  <=>  HU >= ceil(t). inside is rounded up, outside down, so each keeps its side of t.
  const int t = static_cast<int>(std::clamp(std::ceil(threshold_hu), -40000.0, 40000.0));
  const int inside = static_cast<int>(std::clamp(std::ceil(inside_hu), -32768.0, 32767.0));
  const int outside = static_cast<int>(std::clamp(std::floor(outside_hu), -32768.0, 32767.0));
  const int in_v = std::max(inside, t);       // stays >= t even after clamping
  const int out_v = std::min(outside, t - 1); // stays < t

  const std::int64_t slice = hu.geometry.dims[0] * hu.geometry.dims[1];
  tbb::parallel_for(std::int64_t{0}, hu.geometry.dims[2], [&](std::int64_t k) {
    const std::int16_t* src = hu.voxels.data() + k * slice;
    const std::uint8_t* m = final_mask.voxels.data() + k * slice;
    std::int16_t* dst = out.voxels.data() + k * slice;
    for (std::int64_t v = 0; v < slice; ++v) {
      const int h = src[v];
      const bool above = h >= t;
      int r = h;
      if (m[v] != 0 && !above) r = std::max(h, in_v);
      else if (m[v] == 0 && above) r = std::min(h, out_v);
      dst[v] = static_cast<std::int16_t>(r);
    }
  });
}

}  // namespace

void edit_surface_field(Volume& field, const LabelMap& final_mask, double threshold_hu, double inside_hu,
                        double outside_hu) {
  edit(field, final_mask, threshold_hu, inside_hu, outside_hu, field);  // each voxel reads before it writes
}

Volume surface_field(const Volume& hu, const LabelMap& final_mask, double threshold_hu, double inside_hu,
                     double outside_hu) {
  Volume out;
  out.geometry = hu.geometry;
  out.voxels.resize(hu.voxels.size());
  edit(hu, final_mask, threshold_hu, inside_hu, outside_hu, out);
  return out;
}

}  // namespace ivorybill::volume
