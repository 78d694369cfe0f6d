#include "volume/hu_statistics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <array>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

constexpr int kLowestHu = -32768;
constexpr int kHuValues = 65536;  // every int16 value

// Exact per-HU counts (one bin per int16 value, 512 KiB): exact percentiles and any bin width afterwards.
struct Counts {
  std::vector<std::int64_t> per_hu = std::vector<std::int64_t>(kHuValues, 0);
};

}  // namespace

std::string HuStatisticsOptions::validate() const {
  if (bin_width_hu < 1 || bin_width_hu > 4096)
    return fmt::format("bin_width_hu is {}; it must be between 1 and 4096 HU", bin_width_hu);
  return "";
}

const std::vector<HuBand>& reporting_bands() {
  static const std::vector<HuBand> bands = {
      {"air", kLowestHu, -500},        // air −1000 (thesis ch. 4)
      {"low_density", -500, -100},     // partial-volume air/tissue, fat, feathers at coarse voxels
      {"soft_tissue", -100, 300},      // soft tissue +40…+80 (thesis ch. 4), with noise and blur
      {"bone", 300, 2500},             // bone up to about +1000 (thesis ch. 4), dense cortex above
      {"metal", 2500, 32768},          // top of the HU range: embedded lead (thesis ch. 4)
  };
  return bands;
}

HuStatistics compute_hu_statistics(const Volume& volume, const HuStatisticsOptions& options,
                                   const ProgressCallback& progress) {
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("hu_statistics: " + why);
  const std::int64_t n = static_cast<std::int64_t>(volume.voxels.size());
  if (n == 0) throw InvalidInputError("hu_statistics: the volume has no voxels");

  const std::int64_t slice = volume.geometry.dims[0] * volume.geometry.dims[1];
  const std::int64_t slices = volume.geometry.dims[2];
  Counts total = tbb::parallel_reduce(
      tbb::blocked_range<std::int64_t>(0, slices), Counts{},
      [&](const tbb::blocked_range<std::int64_t>& r, Counts acc) {
        for (std::int64_t k = r.begin(); k != r.end(); ++k) {
          const std::int16_t* p = volume.voxels.data() + k * slice;
          for (std::int64_t v = 0; v < slice; ++v) ++acc.per_hu[p[v] - kLowestHu];
        }
        return acc;
      },
      [](Counts a, const Counts& b) {
        for (int i = 0; i < kHuValues; ++i) a.per_hu[i] += b.per_hu[i];
        return a;
      });
  report_progress(progress, "HU histogram", 1.0);

  HuStatistics s;
  s.voxel_count = n;
  s.voxel_volume_mm3 = volume.geometry.voxel_volume_mm3();
  int lo = 0, hi = kHuValues - 1;
  while (total.per_hu[lo] == 0) ++lo;
  while (total.per_hu[hi] == 0) --hi;
  s.min_hu = lo + kLowestHu;
  s.max_hu = hi + kLowestHu;

  double sum = 0, sum2 = 0;
  for (int i = lo; i <= hi; ++i) {
    double hu = i + kLowestHu, c = static_cast<double>(total.per_hu[i]);
    sum += c * hu;
    sum2 += c * hu * hu;
  }
  s.mean_hu = sum / n;
  s.std_hu = std::sqrt(std::max(0.0, sum2 / n - s.mean_hu * s.mean_hu));

  // Exact percentiles: the smallest HU whose cumulative count reaches p% of the voxels.
  const std::array<double, 7> wanted = {1, 5, 25, 50, 75, 95, 99};
  std::int64_t cumulative = 0;
  std::size_t next = 0;
  for (int i = lo; i <= hi && next < wanted.size(); ++i) {
    cumulative += total.per_hu[i];
    while (next < wanted.size() && cumulative >= static_cast<std::int64_t>(std::ceil(wanted[next] / 100.0 * n))) {
      s.percentiles.emplace_back(wanted[next], i + kLowestHu);
      ++next;
    }
  }

  for (const auto& band : reporting_bands()) {
    std::int64_t c = 0;
    for (int hu = std::max(band.low_hu, s.min_hu); hu < band.high_hu && hu <= s.max_hu; ++hu) c += total.per_hu[hu - kLowestHu];
    s.band_fractions.emplace_back(band.name, static_cast<double>(c) / n);
  }

  // Bins aligned to multiples of the bin width so histograms of two scans line up.
  const int w = options.bin_width_hu;
  s.bin_width_hu = w;
  s.histogram_first_hu = static_cast<int>(std::floor(static_cast<double>(s.min_hu) / w)) * w;
  const int bins = (s.max_hu - s.histogram_first_hu) / w + 1;
  s.histogram.assign(bins, 0);
  for (int i = lo; i <= hi; ++i) s.histogram[(i + kLowestHu - s.histogram_first_hu) / w] += total.per_hu[i];
  return s;
}

nlohmann::json HuStatistics::to_json(bool with_histogram) const {
  nlohmann::json j;
  j["voxel_count"] = voxel_count;
  j["voxel_volume_mm3"] = voxel_volume_mm3;
  j["min_hu"] = min_hu;
  j["max_hu"] = max_hu;
  j["mean_hu"] = mean_hu;
  j["std_hu"] = std_hu;
  nlohmann::json p = nlohmann::json::object();
  for (const auto& [percent, hu] : percentiles) p[fmt::format("p{:g}", percent)] = hu;
  j["percentiles_hu"] = p;
  nlohmann::json b = nlohmann::json::object();
  for (const auto& [name, fraction] : band_fractions) b[name] = fraction;
  j["band_fractions"] = b;
  if (with_histogram) {
    j["histogram"] = {{"first_hu", histogram_first_hu}, {"bin_width_hu", bin_width_hu}, {"counts", histogram}};
  }
  return j;
}

}  // namespace ivorybill::volume
