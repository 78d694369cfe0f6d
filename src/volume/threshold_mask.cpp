#include "volume/threshold_mask.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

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

// Sizes `voxels` to n zero bytes. For a thesis-size mask (540 MB) the kernel's page faults on 4 KiB pages
// cost more than the thresholding itself (measured 1.5–2 s on the 2-core build machine); asking for
// transparent huge pages on the still-untouched allocation first cuts that to well under 0.1 s once warm.
void resize_zeroed(std::vector<std::uint8_t>& voxels, std::size_t n) {
  voxels.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const auto begin = reinterpret_cast<std::uintptr_t>(voxels.data());
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = (begin + n) & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);  // a hint; failure is fine
#endif
  voxels.resize(n);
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
  resize_zeroed(mask.voxels, static_cast<std::size_t>(n));
  const std::int64_t slice = volume.geometry.dims[0] * volume.geometry.dims[1];
  const Tally total = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, volume.geometry.dims[2]), Tally{},
      [&](const tbb::blocked_range<std::int64_t>& r, Tally t) {
        for (std::int64_t k = r.begin(); k != r.end(); ++k) {
          const std::int16_t* in = volume.voxels.data() + k * slice;
          std::uint8_t* out = mask.voxels.data() + k * slice;
          // Narrow types in the loop so it vectorises: int16 compares, a 32-bit count per slice.
          const std::int16_t lo16 = static_cast<std::int16_t>(std::clamp(lo, -32768, 32767));
          const std::int16_t hi16 = static_cast<std::int16_t>(std::clamp(hi, -32768, 32767));
          const bool no_high = hi > 32767, none = lo > 32767;
          std::uint32_t count = 0;
          std::int16_t mn = 32767, mx = -32768;
          for (std::int64_t v = 0; v < slice; ++v) {
            const std::int16_t hu = in[v];
            const std::uint8_t s = static_cast<std::uint8_t>(!none & (hu >= lo16) & (no_high | (hu < hi16)));
            out[v] = s;
            count += s;
            mn = std::min(mn, hu);
            mx = std::max(mx, hu);
          }
          t.selected += count;
          t.min_hu = std::min<int>(t.min_hu, mn);
          t.max_hu = std::max<int>(t.max_hu, mx);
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
