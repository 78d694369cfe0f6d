#include "volume/threshold_mask.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

struct Tally {
  std::int64_t selected = 0;
  int min_hu = 32767, max_hu = -32768;
};

std::string band_text(double low_hu, std::optional<double> high_hu) {
  return high_hu ? fmt::format("band {:g} <= HU < {:g}", low_hu, *high_hu) : fmt::format("threshold {:g} HU", low_hu);
}

}  // namespace

LabelMap threshold_mask(const Volume& volume, double low_hu, std::optional<double> high_hu,
                        const ProgressCallback& progress) {
  if (!std::isfinite(low_hu)) throw ConfigError(fmt::format("threshold_mask: low_hu is {}; it must be finite", low_hu));
  if (high_hu && (!std::isfinite(*high_hu) || *high_hu <= low_hu))
    throw ConfigError(fmt::format("threshold_mask: high_hu is {:g}; it must be finite and above low_hu {:g}", *high_hu, low_hu));
  const std::int64_t n = volume.geometry.voxel_count();
  if (n == 0 || static_cast<std::int64_t>(volume.voxels.size()) != n)
    throw InvalidInputError("threshold_mask: the volume has no voxels (or fewer than its dimensions say)");

  // HU are integers, so low <= HU < high is exactly lo <= HU < hi with the ceilings: an integer compare the
  // compiler vectorises. Clamped to int range so thresholds beyond the int16 scale still compare right.
  const int lo = static_cast<int>(std::clamp(std::ceil(low_hu), -40000.0, 40000.0));
  const int hi = high_hu ? static_cast<int>(std::clamp(std::ceil(*high_hu), -40000.0, 40000.0)) : 40000;

  LabelMap mask;
  mask.geometry = volume.geometry;
  mask.voxels.resize(static_cast<std::size_t>(n));
  const std::int64_t slice = volume.geometry.dims[0] * volume.geometry.dims[1];
  const Tally total = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, volume.geometry.dims[2]), Tally{},
      [&](const tbb::blocked_range<std::int64_t>& r, Tally t) {
        for (std::int64_t k = r.begin(); k != r.end(); ++k) {
          const std::int16_t* in = volume.voxels.data() + k * slice;
          std::uint8_t* out = mask.voxels.data() + k * slice;
          std::int64_t count = 0;
          int mn = t.min_hu, mx = t.max_hu;
          for (std::int64_t v = 0; v < slice; ++v) {
            const int hu = in[v];
            const std::uint8_t s = static_cast<std::uint8_t>((hu >= lo) & (hu < hi));
            out[v] = s;
            count += s;
            mn = std::min(mn, hu);
            mx = std::max(mx, hu);
          }
          t.selected += count;
          t.min_hu = mn;
          t.max_hu = mx;
        }
        return t;
      },
      [](Tally a, const Tally& b) {
        a.selected += b.selected;
        a.min_hu = std::min(a.min_hu, b.min_hu);
        a.max_hu = std::max(a.max_hu, b.max_hu);
        return a;
      });
  report_progress(progress, "threshold mask", 1.0);

  if (total.selected == 0 || total.selected == n)
    throw InvalidInputError(fmt::format(
        "threshold_mask: {} selects {} of {} voxels ({}); the volume's range is {}…{} HU — choose a threshold "
        "inside that range that separates the tissues (see the HU histogram or suggest_thresholds)",
        band_text(low_hu, high_hu), total.selected, n, total.selected == 0 ? "none" : "all", total.min_hu,
        total.max_hu));
  return mask;
}

}  // namespace ivorybill::volume
