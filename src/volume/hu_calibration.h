// Calibration of a scan's values to Hounsfield units from the scan's own histogram (docs/hu_calibration.md).
//
// Many scans are not in HU: a clinical series whose RescaleIntercept is missing (air at 0 instead of −1000),
// a micro-CT stack of raw grey values (uint16 0…65535). Every later step thresholds in HU, so such a scan
// is mapped linearly by two points the histogram itself shows: the air/background peak -> air −1000 HU and
// the soft-tissue peak -> soft tissue +60 HU (the middle of the +40…+80 HU of thesis ch. 4; the phantom's
// nominal soft tissue, phantom/phantom.h; docs/references.md, "Hounsfield scale").
//
// Method ("two modes on a range-scaled histogram"):
//  1. The exact histogram of the integer codes a volume holds (one bin per code; `value_slope` and
//     `value_intercept` say what value a code stands for, e.g. a uint16 stored value shifted into int16).
//  2. Padding is left out: a single code at either end of the occupied range, separated from the rest by a
//     gap of more than 1 % of that range, is a fill value (scanners fill the outside of the field of view
//     with −3024 or −2048 HU), not a material.
//  3. A coarse histogram of `coarse_bins` bins over the 0.1 % … 99.9 % quantiles (widened by 2 % on each
//     side), so that the bin width follows the data's range whatever its units; smoothed with one bin.
//  4. Modes are its local maxima. A mode is real when its topographic prominence (height above the higher
//     of its two saddles) is above the counting noise, 4 sqrt(height); it stands out when its saddle is at
//     most 1 / min_peak_ratio of its height. Air is the lowest mode that stands out (air is the least dense
//     material of a specimen scan); soft tissue is the highest mode above it that stands out (as the
//     thresholds stage takes the highest count of its soft-tissue window).
//  5. Each mode is refined on the exact histogram, smoothed with the equivalent of 10 HU (the threshold
//     suggestion's smoothing) at the scale the coarse modes imply, to a fraction of a code.
// Decisions (calibrate_to_hu, automatic mode): the air mode within hu_air_low…hu_air_high means the
// values are already HU and are kept (a warning when the tissue mode is not within its HU window); else
// the two modes give the calibration. When no two modes can be found, values whose bulk lies on the HU
// scale of CT are kept with a warning; other values are an InvalidInputError saying why.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"

namespace ivorybill::volume {

// Voxel counts of every integer code of a volume from the smallest to the largest code present, and the
// linear map from a code to the value it stands for (value_slope > 0).
struct CodeHistogram {
  int first_code = 0;                // code of counts[0]
  std::vector<std::int64_t> counts;  // one bin per code
  double value_slope = 1.0, value_intercept = 0.0;

  std::int64_t total() const;
  double value(double code) const { return value_slope * code + value_intercept; }
  // The smallest code whose cumulative count reaches `fraction` (0…1) of the total.
  int quantile_code(double fraction) const;
};

// Throws ConfigError when value_slope is not finite and > 0, InvalidInputError for an empty volume.
CodeHistogram code_histogram(const Volume& codes, double value_slope = 1.0, double value_intercept = 0.0);

struct HuCalibrationOptions {
  // "Already HU": the air peak within this window (air −1000 HU, thesis ch. 4; −1024 where scanners clip)...
  double hu_air_low = -1100, hu_air_high = -900;
  // ...and the soft-tissue peak within this one (soft tissue +40…+80 HU, thesis ch. 4, widened for fat,
  // fluid-soaked specimens and noise).
  double hu_tissue_low = -100, hu_tissue_high = 250;
  // The two points of a calibration: air −1000 HU, soft tissue +60 HU (thesis ch. 4; phantom/phantom.h).
  double air_hu = -1000, tissue_hu = 60;
  int coarse_bins = 256;        // bins of the range-scaled histogram, 16 … 4096
  double min_peak_ratio = 2.0;  // a mode stands out: its saddle is at most height / ratio; > 1
  // Fewer stored levels between the two modes than this: one level would be more than a tenth of the
  // air/tissue step, too coarse to place an isosurface to a fraction of a voxel.
  int min_mode_separation_levels = 10;
  std::string validate() const;
};

struct HistogramModes {
  bool found = false;
  std::string failure;                   // when not found: why, with the values seen
  double air_code = 0, tissue_code = 0;  // refined, in codes
  double air = 0, tissue = 0;            // the same as values
  std::string padding;                   // the fill values left out, in words ("" when none)
};

// Never throws for data that has no modes: `found` is false and `failure` says why.
HistogramModes find_air_and_tissue_modes(const CodeHistogram& histogram, const HuCalibrationOptions& options = {});

enum class CalibrationMode { automatic, none, two_point };
std::string to_string(CalibrationMode mode);  // "auto", "none", "two_point"

struct HuCalibrationRequest {
  CalibrationMode mode = CalibrationMode::automatic;
  double air_value = 0, tissue_value = 0;  // two_point: the values of air and soft tissue
};

struct HuCalibration {
  CalibrationMode mode = CalibrationMode::automatic;
  bool detected_hu = false;                       // automatic: the values were taken to be HU already
  bool calibrated = false;                        // HU = slope * value + intercept with a map other than the identity
  std::optional<double> air_value, tissue_value;  // the two modes found, or the two points given (values)
  double slope = 1.0, intercept = 0.0;            // HU = slope * value + intercept
  std::string method;                             // what was found and decided, in words
  std::vector<std::string> warnings;
  nlohmann::json to_json() const;
};

// The map air_value -> air_hu, tissue_value -> tissue_hu. ConfigError when a value is not finite or
// air_value is not below tissue_value (an inverted contrast is not supported).
HuCalibration two_point_calibration(double air_value, double tissue_value, const HuCalibrationOptions& options = {});

// See the header comment. ConfigError for bad options or two points; InvalidInputError when automatic
// calibration finds values that are neither HU nor calibratable.
HuCalibration calibrate_to_hu(const CodeHistogram& histogram, const HuCalibrationRequest& request,
                              const HuCalibrationOptions& options = {});

}  // namespace ivorybill::volume
