#include "volume/hu_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

// The HU scale of CT (12 bits, −1024…+3071; phantom/phantom.h hu_min/hu_max): where the bulk of an HU scan lies.
constexpr double ct_scale_low_hu = -1024, ct_scale_high_hu = 3071;

// The thresholds stage smooths its HU histogram with 10 HU (ThresholdSuggestionOptions::smoothing_sigma_hu);
// the refinement smooths with the same share of the air/soft-tissue step.
constexpr double refinement_sigma_hu = 10;

// Counting noise: a smoothed count c fluctuates by about sqrt(c); a bump four times that is a population.
constexpr double noise_sigmas = 4;

// Padding is a single code at an end of the occupied range, separated from the rest by more than this share
// of the range, with a continuous population (at least min_population_codes distinct codes) beside it.
constexpr double padding_gap_fraction = 0.01;
constexpr int min_population_codes = 16;

// The coarse histogram spans the 0.1 % … 99.9 % quantiles, widened by this share on each side so that a
// population at either quantile still shows as a peak with a flank on both sides.
constexpr double tail_fraction = 0.001;
constexpr double range_margin_fraction = 0.02;

std::vector<double> smoothed(const std::vector<double>& h, double sigma) {
  const int half = static_cast<int>(std::ceil(4 * sigma));
  std::vector<double> kernel(2 * half + 1);
  double sum = 0;
  for (int d = -half; d <= half; ++d) sum += kernel[d + half] = std::exp(-0.5 * d * d / (sigma * sigma));
  const int n = static_cast<int>(h.size());
  std::vector<double> out(h.size(), 0.0);
  for (int b = 0; b < n; ++b) {
    if (h[b] == 0) continue;
    for (int d = -half; d <= half; ++d)
      if (b + d >= 0 && b + d < n) out[b + d] += h[b] * kernel[d + half] / sum;
  }
  return out;
}

struct Peak {
  int bin = 0;
  double height = 0, saddle = 0;
  double prominence() const { return height - saddle; }
  bool real() const { return prominence() >= noise_sigmas * std::sqrt(height); }
  bool stands_out(double ratio) const { return saddle * ratio <= height; }
};

// Local maxima of `s` (zero outside) with their saddles: on each side the lowest count before a higher bin
// (or the end, which counts as 0); the saddle is the higher of the two.
std::vector<Peak> peaks_of(const std::vector<double>& s) {
  const int n = static_cast<int>(s.size());
  auto at = [&](int b) { return b >= 0 && b < n ? s[b] : 0.0; };
  std::vector<Peak> peaks;
  for (int b = 0; b < n; ++b) {
    if (!(s[b] > at(b - 1) && s[b] >= at(b + 1))) continue;
    double left = s[b], right = s[b];
    int j = b - 1;
    for (; j >= 0 && s[j] <= s[b]; --j) left = std::min(left, s[j]);
    if (j < 0) left = 0;
    j = b + 1;
    for (; j < n && s[j] <= s[b]; ++j) right = std::min(right, s[j]);
    if (j >= n) right = 0;
    peaks.push_back({b, s[b], std::max(left, right)});
  }
  return peaks;
}

// The code of highest density near `centre` (within `reach` codes) on counts smoothed with `sigma` codes,
// to a fraction of a code by a parabola through the best code and its neighbours.
double refined_mode(const std::vector<std::int64_t>& counts, double centre, double reach, double sigma, int lo,
                    int hi) {
  const int half = static_cast<int>(std::ceil(4 * sigma));
  std::vector<double> kernel(2 * half + 1);
  for (int d = -half; d <= half; ++d) kernel[d + half] = std::exp(-0.5 * d * d / (sigma * sigma));
  auto density = [&](int x) {
    double sum = 0;
    for (int d = std::max(-half, lo - x); d <= std::min(half, hi - x); ++d) sum += counts[x + d] * kernel[d + half];
    return sum;
  };
  const int from = std::max(lo, static_cast<int>(std::floor(centre - reach)));
  const int to = std::min(hi, static_cast<int>(std::ceil(centre + reach)));
  if (from > to) return std::clamp(centre, static_cast<double>(lo), static_cast<double>(hi));
  int best = from;
  double best_density = -1;
  for (int x = from; x <= to; ++x)
    if (double d = density(x); d > best_density) best = x, best_density = d;
  if (best <= lo || best >= hi) return best;
  const double a = density(best - 1), c = density(best + 1), curvature = a - 2 * best_density + c;
  if (!(curvature < 0)) return best;
  return best + std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5);
}

std::string percent(std::int64_t part, std::int64_t total) {
  return fmt::format("{:.1f} %",
                     100.0 * static_cast<double>(part) / static_cast<double>(std::max<std::int64_t>(total, 1)));
}

}  // namespace

std::int64_t CodeHistogram::total() const {
  std::int64_t t = 0;
  for (std::int64_t c : counts) t += c;
  return t;
}

int CodeHistogram::quantile_code(double fraction) const {
  const std::int64_t n = total();
  const auto wanted =
      std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(fraction * static_cast<double>(n))));
  std::int64_t cumulative = 0;
  for (std::size_t b = 0; b < counts.size(); ++b) {
    cumulative += counts[b];
    if (cumulative >= wanted) return first_code + static_cast<int>(b);
  }
  return first_code + static_cast<int>(counts.size()) - 1;
}

CodeHistogram code_histogram(const Volume& codes, double value_slope, double value_intercept) {
  if (!(std::isfinite(value_slope) && value_slope > 0 && std::isfinite(value_intercept)))
    throw ConfigError(
        fmt::format("code histogram: value = {} * code + {}; the slope must be finite and > 0 and the "
                    "intercept finite",
                    value_slope, value_intercept));
  if (codes.voxels.empty()) throw InvalidInputError("code histogram: the volume has no voxels");
  std::vector<std::int64_t> all(65536, 0);
  for (std::int16_t v : codes.voxels) ++all[static_cast<std::size_t>(v + 32768)];
  std::size_t lo = 0, hi = all.size() - 1;
  while (all[lo] == 0) ++lo;
  while (all[hi] == 0) --hi;
  CodeHistogram h;
  h.first_code = static_cast<int>(lo) - 32768;
  h.counts.assign(all.begin() + static_cast<std::ptrdiff_t>(lo), all.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
  h.value_slope = value_slope;
  h.value_intercept = value_intercept;
  return h;
}

std::string HuCalibrationOptions::validate() const {
  for (double v : {hu_air_low, hu_air_high, hu_tissue_low, hu_tissue_high, air_hu, tissue_hu})
    if (!std::isfinite(v)) return "every HU level and window bound must be finite";
  if (!(hu_air_low < hu_air_high && hu_air_high < hu_tissue_low && hu_tissue_low < hu_tissue_high))
    return fmt::format("the HU windows air {:g}…{:g} and soft tissue {:g}…{:g} must be non-empty and in this order",
                       hu_air_low, hu_air_high, hu_tissue_low, hu_tissue_high);
  if (!(air_hu < tissue_hu)) return fmt::format("air_hu {:g} must be below tissue_hu {:g}", air_hu, tissue_hu);
  if (coarse_bins < 16 || coarse_bins > 4096)
    return fmt::format("coarse_bins is {}; it must be 16 … 4096", coarse_bins);
  if (!(min_peak_ratio > 1)) return fmt::format("min_peak_ratio is {}; it must be > 1", min_peak_ratio);
  if (min_mode_separation_levels < 1)
    return fmt::format("min_mode_separation_levels is {}; it must be >= 1", min_mode_separation_levels);
  return "";
}

HistogramModes find_air_and_tissue_modes(const CodeHistogram& h, const HuCalibrationOptions& o) {
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("HU calibration: " + why);
  HistogramModes m;
  const std::int64_t total = h.total();
  if (total == 0) {
    m.failure = "the histogram is empty";
    return m;
  }
  auto value_text = [&](double code) { return fmt::format("{:.6g}", h.value(code)); };

  // Occupied range, then padding at either end.
  CodeHistogram use = h;
  std::vector<std::int64_t>& c = use.counts;
  const int n = static_cast<int>(c.size());
  int first = 0, last = n - 1;
  while (c[first] == 0) ++first;
  while (c[last] == 0) --last;
  const int distinct = static_cast<int>(std::count_if(c.begin(), c.end(), [](std::int64_t x) { return x > 0; }));
  const double span = last - first;
  std::vector<std::string> padding;
  auto drop = [&](int code_index, int gap) {
    if (gap > 1 && gap > padding_gap_fraction * span && distinct - 1 >= min_population_codes) {
      padding.push_back(fmt::format("{} ({} voxels, {})", value_text(h.first_code + code_index), c[code_index],
                                    percent(c[code_index], total)));
      c[code_index] = 0;
      return true;
    }
    return false;
  };
  if (first < last) {
    int next = first + 1;
    while (c[next] == 0) ++next;
    int below = last - 1;
    while (c[below] == 0) --below;
    const int low = first, high = last;
    if (drop(low, next - low)) first = next;
    if (below >= first && drop(high, high - below)) last = below;
  }
  for (std::size_t k = 0; k < padding.size(); ++k) m.padding += (k ? ", " : "fill values left out: ") + padding[k];

  const int lo = use.quantile_code(tail_fraction) - use.first_code;
  const int hi = use.quantile_code(1 - tail_fraction) - use.first_code;
  if (hi == lo) {
    m.failure = fmt::format("a single mode: {} of the voxels hold the value {}; nothing to calibrate from",
                            percent(c[lo], total), value_text(h.first_code + lo));
    return m;
  }

  // The range-scaled histogram.
  const int range_codes = hi - lo + 1;
  const int margin = static_cast<int>(std::ceil(range_margin_fraction * range_codes)) + 1;
  const int start = lo - margin;  // code index of bin 0's first code; may be below 0
  const int width = std::max(1, (range_codes + 2 * margin + o.coarse_bins - 1) / o.coarse_bins);
  const int bins = (range_codes + 2 * margin + width - 1) / width;
  std::vector<double> coarse(bins, 0.0);
  for (int x = std::max(0, start); x < std::min(n, start + bins * width); ++x)
    coarse[(x - start) / width] += static_cast<double>(c[x]);
  const std::vector<double> s = smoothed(coarse, 1.0);
  auto centre_code = [&](int bin) { return start + bin * width + 0.5 * (width - 1); };  // code index

  const std::vector<Peak> peaks = peaks_of(s);
  auto air = std::find_if(peaks.begin(), peaks.end(),
                          [&](const Peak& p) { return p.real() && p.stands_out(o.min_peak_ratio); });
  if (air == peaks.end()) {
    m.failure = "no mode stands out of the histogram";
    return m;
  }
  const Peak* tissue = nullptr;
  const Peak* candidate = nullptr;
  for (auto p = air + 1; p != peaks.end(); ++p) {
    if (!p->real()) continue;
    if (p->stands_out(o.min_peak_ratio)) {
      if (!tissue || p->height > tissue->height) tissue = &*p;
    } else if (!candidate || p->height > candidate->height) {
      candidate = &*p;
    }
  }
  const std::string air_text = value_text(h.first_code + centre_code(air->bin));
  if (!tissue) {
    if (!candidate)
      m.failure = fmt::format(
          "a single mode: the air/background peak at {} and nothing above it that rises out of "
          "the counting noise; nothing to calibrate from",
          air_text);
    else
      m.failure = fmt::format(
          "no second mode stands out above the air/background peak at {}: the strongest "
          "candidate, at {}, is only {:.2f} times the lowest count between them (at least {:g} "
          "needed)",
          air_text, value_text(h.first_code + centre_code(candidate->bin)),
          candidate->saddle > 0 ? candidate->height / candidate->saddle : INFINITY, o.min_peak_ratio);
    return m;
  }

  // Refinement on the exact histogram.
  const double step_codes = centre_code(tissue->bin) - centre_code(air->bin);
  const double sigma = std::max(0.5, step_codes * refinement_sigma_hu / (o.tissue_hu - o.air_hu));
  const double reach = 1.5 * width + 1;
  const double air_index = refined_mode(c, centre_code(air->bin), reach, sigma, first, last);
  const double tissue_index = refined_mode(c, centre_code(tissue->bin), reach, sigma, first, last);
  m.air_code = h.first_code + air_index;
  m.tissue_code = h.first_code + tissue_index;
  m.air = h.value(m.air_code);
  m.tissue = h.value(m.tissue_code);
  if (tissue_index - air_index < o.min_mode_separation_levels) {
    m.failure = fmt::format(
        "the air/background peak at {} and the soft-tissue peak at {} are only {:.1f} stored levels "
        "apart (at least {} needed): the values are too coarse to calibrate",
        value_text(m.air_code), value_text(m.tissue_code), tissue_index - air_index, o.min_mode_separation_levels);
    return m;
  }
  m.found = true;
  return m;
}

std::string to_string(CalibrationMode mode) {
  switch (mode) {
    case CalibrationMode::automatic:
      return "auto";
    case CalibrationMode::none:
      return "none";
    case CalibrationMode::two_point:
      return "two_point";
  }
  return "?";
}

HuCalibration two_point_calibration(double air_value, double tissue_value, const HuCalibrationOptions& o) {
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("HU calibration: " + why);
  if (!std::isfinite(air_value) || !std::isfinite(tissue_value))
    throw ConfigError(fmt::format("HU calibration: the air value {} and the soft-tissue value {} must be finite",
                                  air_value, tissue_value));
  if (!(air_value < tissue_value))
    throw ConfigError(fmt::format(
        "HU calibration: the air value {:g} must be below the soft-tissue value {:g}; the two points map air to {:g} "
        "HU "
        "and soft tissue to {:+g} HU, and a scan whose air is brighter than its tissue (inverted contrast) is not "
        "supported",
        air_value, tissue_value, o.air_hu, o.tissue_hu));
  HuCalibration cal;
  cal.mode = CalibrationMode::two_point;
  cal.air_value = air_value;
  cal.tissue_value = tissue_value;
  cal.slope = (o.tissue_hu - o.air_hu) / (tissue_value - air_value);
  cal.intercept = o.air_hu - cal.slope * air_value;
  cal.calibrated = !(cal.slope == 1.0 && cal.intercept == 0.0);
  cal.method = fmt::format("two points: air {:g} -> {:g} HU, soft tissue {:g} -> {:+g} HU; HU = {:.6g} * value {:+.6g}",
                           air_value, o.air_hu, tissue_value, o.tissue_hu, cal.slope, cal.intercept);
  return cal;
}

HuCalibration calibrate_to_hu(const CodeHistogram& h, const HuCalibrationRequest& request,
                              const HuCalibrationOptions& o) {
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("HU calibration: " + why);
  if (request.mode == CalibrationMode::none) {
    HuCalibration cal;
    cal.mode = CalibrationMode::none;
    cal.method = "values taken as they are (no calibration asked for)";
    return cal;
  }
  if (request.mode == CalibrationMode::two_point)
    return two_point_calibration(request.air_value, request.tissue_value, o);

  const HistogramModes m = find_air_and_tissue_modes(h, o);
  const std::string padding = m.padding.empty() ? "" : "; " + m.padding;
  HuCalibration cal;
  cal.mode = CalibrationMode::automatic;
  if (m.found) {
    cal.air_value = m.air;
    cal.tissue_value = m.tissue;
    const bool air_hu = m.air >= o.hu_air_low && m.air <= o.hu_air_high;
    const bool tissue_hu = m.tissue >= o.hu_tissue_low && m.tissue <= o.hu_tissue_high;
    const std::string peaks = fmt::format("air/background peak at {:.6g}, soft-tissue peak at {:.6g}", m.air, m.tissue);
    if (air_hu) {
      cal.detected_hu = true;
      cal.method = fmt::format("values are HU: {} (HU windows {:g}…{:g} and {:g}…{:g}){}", peaks, o.hu_air_low,
                               o.hu_air_high, o.hu_tissue_low, o.hu_tissue_high, padding);
      if (!tissue_hu)
        cal.warnings.push_back(fmt::format(
            "the air peak lies at {:.6g}, as in HU, but the second peak, at {:.6g}, is not soft tissue ({:g}…{:g} HU); "
            "the values were taken as HU; give load.calibrate two points if they are not",
            m.air, m.tissue, o.hu_tissue_low, o.hu_tissue_high));
      return cal;
    }
    HuCalibration two = two_point_calibration(m.air, m.tissue, o);
    two.mode = CalibrationMode::automatic;
    two.method = fmt::format("calibrated from the histogram: {}; {}{}", peaks,
                             two.method.substr(two.method.find("HU = ")), padding);
    two.warnings.push_back(fmt::format(
        "the values are not HU ({}; HU would put air near {:g} HU); calibrated to HU = {:.6g} * value {:+.6g} "
        "(air -> {:g} HU, soft tissue -> {:+g} HU)",
        peaks, o.air_hu, two.slope, two.intercept, o.air_hu, o.tissue_hu));
    return two;
  }

  // No two modes: keep values that lie on the HU scale, refuse the rest.
  const double median = h.value(h.quantile_code(0.5));
  const double low = h.value(h.quantile_code(tail_fraction));
  const double high = h.value(h.quantile_code(1 - tail_fraction));
  if (median >= ct_scale_low_hu && median <= ct_scale_high_hu && low >= o.hu_air_low) {
    cal.detected_hu = true;
    cal.method = fmt::format(
        "values taken as HU: no two modes to check them by ({}), and their bulk lies on the HU "
        "scale (median {:.6g}, 0.1 % quantile {:.6g}){}",
        m.failure, median, low, padding);
    cal.warnings.push_back(
        fmt::format("the calibration could not be checked: {}; the values (median {:.6g}) were "
                    "taken as HU",
                    m.failure, median));
    return cal;
  }
  throw InvalidInputError(fmt::format(
      "HU calibration: the values (0.1 % … 99.9 % quantiles {:.6g} … {:.6g}, median {:.6g}) are not HU and cannot be "
      "calibrated from the histogram: {}; give the two points (load.calibrate: {{air: V, tissue: V}}) or "
      "load.rescale_slope / rescale_intercept with load.calibrate: none",
      low, high, median, m.failure));
}

nlohmann::json HuCalibration::to_json() const {
  auto optional = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"mode", to_string(mode)},
                      {"detected_hu", detected_hu},
                      {"calibrated", calibrated},
                      {"air_value", optional(air_value)},
                      {"tissue_value", optional(tissue_value)},
                      {"slope", slope},
                      {"intercept_hu", intercept},
                      {"method", method}};
  return j;
}

}  // namespace ivorybill::volume
