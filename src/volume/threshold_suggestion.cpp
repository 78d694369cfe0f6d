#include "volume/threshold_suggestion.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/hu_statistics.h"

namespace ivorybill::volume {
namespace {

// The histogram on a 1-HU grid from first_hu, smoothed with a truncated (±4 sigma) Gaussian.
std::vector<double> smooth(const std::vector<std::int64_t>& counts, double sigma) {
  std::vector<double> out(counts.size(), 0.0);
  if (sigma <= 0) {
    for (std::size_t b = 0; b < counts.size(); ++b) out[b] = static_cast<double>(counts[b]);
    return out;
  }
  const int half = static_cast<int>(std::ceil(4 * sigma));
  std::vector<double> kernel(2 * half + 1);
  double sum = 0;
  for (int d = -half; d <= half; ++d) sum += kernel[d + half] = std::exp(-0.5 * d * d / (sigma * sigma));
  for (double& w : kernel) w /= sum;
  // Scatter only the occupied bins: a CT histogram spans thousands of HU but most bins are empty or few.
  const std::int64_t n = static_cast<std::int64_t>(counts.size());
  for (std::int64_t b = 0; b < n; ++b) {
    if (counts[b] == 0) continue;
    const double c = static_cast<double>(counts[b]);
    for (int d = -half; d <= half; ++d)
      if (b + d >= 0 && b + d < n) out[b + d] += c * kernel[d + half];
  }
  return out;
}

}  // namespace

std::string ThresholdSuggestionOptions::validate() const {
  if (!(smoothing_sigma_hu >= 0 && smoothing_sigma_hu <= 200))
    return fmt::format("smoothing_sigma_hu is {}; it must be between 0 and 200 HU", smoothing_sigma_hu);
  if (!(air_search_low_hu < air_search_high_hu))
    return fmt::format("air search window {}…{} HU is empty", air_search_low_hu, air_search_high_hu);
  if (!(tissue_search_low_hu < tissue_search_high_hu))
    return fmt::format("tissue search window {}…{} HU is empty", tissue_search_low_hu, tissue_search_high_hu);
  if (!(air_search_high_hu <= tissue_search_low_hu))
    return fmt::format("the air search window (up to {} HU) must lie below the tissue window (from {} HU)",
                       air_search_high_hu, tissue_search_low_hu);
  if (!(min_peak_prominence >= 1)) return fmt::format("min_peak_prominence is {}; it must be >= 1", min_peak_prominence);
  if (!(bone_search_low_hu < metal_hu))
    return fmt::format("bone_search_low_hu {} must be below metal_hu {}", bone_search_low_hu, metal_hu);
  if (!(bone_percentile >= 50 && bone_percentile <= 100))
    return fmt::format("bone_percentile is {}; it must be between 50 and 100", bone_percentile);
  if (min_bone_voxels < 1) return fmt::format("min_bone_voxels is {}; it must be >= 1", min_bone_voxels);
  if (!std::isfinite(nominal_bone_hu)) return "nominal_bone_hu must be finite";
  return "";
}

ThresholdSuggestion suggest_thresholds(const Volume& volume, const ThresholdSuggestionOptions& o,
                                       const ProgressCallback& progress) {
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("threshold suggestion: " + why);
  const HuStatistics stats = compute_hu_statistics(volume, {1}, sub_progress(progress, 0, 0.9));
  const int first = stats.histogram_first_hu;  // bin b holds HU first + b (1-HU bins)
  const std::vector<double> h = smooth(stats.histogram, o.smoothing_sigma_hu);
  const int n = static_cast<int>(h.size());
  auto bin_of = [&](double hu) { return static_cast<int>(std::lround(hu)) - first; };
  auto value = [&](int b) { return b >= 0 && b < n ? h[b] : 0.0; };

  // Highest smoothed bin of [lo_hu, hi_hu] inside the histogram, or -1 if the window holds nothing.
  auto argmax = [&](double lo_hu, double hi_hu) {
    int best = -1;
    for (int b = std::max(0, bin_of(lo_hu)); b <= std::min(n - 1, bin_of(hi_hu)); ++b)
      if (h[b] > 0 && (best < 0 || h[b] > h[best])) best = b;
    return best;
  };
  const std::string range = fmt::format("the volume's range is {}…{} HU", stats.min_hu, stats.max_hu);

  const int air = argmax(o.air_search_low_hu, o.air_search_high_hu);
  if (air < 0)
    throw InvalidInputError(fmt::format(
        "threshold suggestion: no air peak: no voxels in the air search window {:g}…{:g} HU ({}); give the "
        "thresholds explicitly or widen the window", o.air_search_low_hu, o.air_search_high_hu, range));

  const int tissue = argmax(o.tissue_search_low_hu, o.tissue_search_high_hu);
  const std::string where = fmt::format("in the smoothed histogram between {:g} and {:g} HU", o.tissue_search_low_hu,
                                        o.tissue_search_high_hu);
  if (tissue < 0)
    throw InvalidInputError(fmt::format("threshold suggestion: no soft-tissue peak {}: no voxels there ({}); give the "
                                        "thresholds explicitly", where, range));
  const bool local_max = value(tissue - 1) <= h[tissue] && value(tissue + 1) <= h[tissue];
  // The partial-volume ramp between the peaks: the mean smoothed count over the middle half between them.
  // A mean, not the minimum, because a sparse ramp dips to single counts between sampling spikes.
  double ramp = 0;
  const int quarter = (tissue - air) / 4;
  for (int b = air + quarter; b <= tissue - quarter; ++b) ramp += h[b];
  ramp /= std::max(1, tissue - 2 * quarter - air + 1);
  const double prominence = ramp > 0 ? h[tissue] / ramp : INFINITY;
  if (!local_max || prominence < o.min_peak_prominence)
    throw InvalidInputError(fmt::format(
        "threshold suggestion: no soft-tissue peak {}: the highest count there is at {} HU, {}; {}; give the "
        "thresholds explicitly",
        where, tissue + first,
        !local_max ? "on the flank of a population outside the window, not a peak"
                   : fmt::format("only {:.2f} times the mean count of the partial-volume ramp between it and the air peak (at least {:g} needed)",
                                 prominence, o.min_peak_prominence),
        range));

  ThresholdSuggestion s;
  s.air_peak_hu = air + first;
  s.tissue_peak_hu = tissue + first;
  s.air_tissue_hu = 0.5 * (s.air_peak_hu + s.tissue_peak_hu);

  // Bone level: a percentile of the raw (unsmoothed) counts in [bone_search_low_hu, metal_hu).
  const int b_lo = std::max(0, static_cast<int>(std::ceil(o.bone_search_low_hu)) - first);
  const int b_hi = std::min(n, static_cast<int>(std::ceil(o.metal_hu)) - first);  // exclusive
  std::int64_t bone = 0;
  for (int b = b_lo; b < b_hi; ++b) bone += stats.histogram[b];
  s.bone_voxels = bone;
  std::string bone_method;
  if (bone >= o.min_bone_voxels) {
    const auto wanted = static_cast<std::int64_t>(std::ceil(o.bone_percentile / 100.0 * static_cast<double>(bone)));
    std::int64_t cumulative = 0;
    int b = b_lo;
    for (; b < b_hi; ++b) {
      cumulative += stats.histogram[b];
      if (cumulative >= std::max<std::int64_t>(wanted, 1)) break;
    }
    s.bone_level_hu = b + first;
    bone_method = fmt::format("bone level = {:g}th percentile of the {} voxels in [{:g}, {:g}) HU", o.bone_percentile,
                              bone, o.bone_search_low_hu, o.metal_hu);
  } else {
    s.bone_level_hu = o.nominal_bone_hu;
    bone_method = fmt::format("only {} voxels in [{:g}, {:g}) HU (fewer than {}): nominal bone level {:g} HU used",
                              bone, o.bone_search_low_hu, o.metal_hu, o.min_bone_voxels, o.nominal_bone_hu);
  }
  s.tissue_bone_hu = 0.5 * (s.tissue_peak_hu + s.bone_level_hu);
  s.method = fmt::format(
      "peak midpoints: histogram smoothed with sigma {:g} HU; air peak in {:g}…{:g} HU, soft-tissue peak in {:g}…{:g} HU; "
      "air/tissue = midway between them; {}; tissue/bone = midway between soft-tissue peak and bone level",
      o.smoothing_sigma_hu, o.air_search_low_hu, o.air_search_high_hu, o.tissue_search_low_hu, o.tissue_search_high_hu,
      bone_method);
  report_progress(progress, "threshold suggestion", 1.0);
  return s;
}

nlohmann::json ThresholdSuggestion::to_json() const {
  return {{"air_tissue_hu", air_tissue_hu}, {"tissue_bone_hu", tissue_bone_hu}, {"air_peak_hu", air_peak_hu},
          {"tissue_peak_hu", tissue_peak_hu}, {"bone_level_hu", bone_level_hu},   {"bone_voxels", bone_voxels},
          {"method", method}};
}

}  // namespace ivorybill::volume
