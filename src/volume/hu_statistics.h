// The Hounsfield-unit histogram and summary statistics of a CT volume (thesis ch. 4, fig. 4.4): the
// first thing to look at before choosing a window or thresholds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

struct HuStatisticsOptions {
  int bin_width_hu = 10;  // HU per histogram bin, >= 1
  std::string validate() const;
};

// A band of the HU scale, used to say how much of the volume is air, soft tissue, bone or metal.
struct HuBand {
  std::string name;
  int low_hu;   // inclusive
  int high_hu;  // exclusive
};
// Descriptive bands from the nominal HU of docs/references.md (thesis ch. 4: air −1000, water 0, soft
// tissue +40…+80, bone up to about +1000; values at the top of the scale are metal). The boundaries are
// midway-ish choices for reporting only; segmentation thresholds are chosen from the histogram later.
const std::vector<HuBand>& reporting_bands();

struct HuStatistics {
  std::int64_t voxel_count = 0;
  double voxel_volume_mm3 = 0;
  int min_hu = 0, max_hu = 0;
  double mean_hu = 0, std_hu = 0;
  std::vector<std::pair<double, int>> percentiles;             // (percent, HU)
  std::vector<std::pair<std::string, double>> band_fractions;  // fraction of voxels per reporting band
  int histogram_first_hu = 0;                                  // lower edge of bin 0, HU
  int bin_width_hu = 0;
  std::vector<std::int64_t> histogram;  // voxel counts per bin

  nlohmann::json to_json(bool with_histogram) const;
};

HuStatistics compute_hu_statistics(const Volume& volume, const HuStatisticsOptions& options = {},
                                   const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
