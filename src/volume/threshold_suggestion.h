// Automatic thresholds for the air/soft-tissue and soft-tissue/bone boundaries, found from the HU
// histogram (thesis ch. 4). They are suggestions: the user can always give thresholds instead.
//
// Method: "peak midpoints on the smoothed histogram".
//  1. The exact 1-HU histogram (compute_hu_statistics) is smoothed with a Gaussian (smoothing_sigma_hu)
//     so that noise and integer spikes (e.g. scanners that clamp outside the field of view to −1024) do not
//     make false peaks.
//  2. Air peak: the highest smoothed bin in air_search (thesis ch. 4 [Q]: air −1000 HU; docs/references.md).
//     Soft-tissue peak: the highest smoothed bin in tissue_search (soft tissue +40…+80 HU [Q], widened for
//     noise, fat and feathers, which have nearly the density of skin [Q]). It must be a local maximum (not the
//     rising flank of the air or bone population at the edge of the window) and stand out: its height must be
//     at least min_peak_prominence times the mean smoothed count over the middle half between the two peaks
//     (the partial-volume ramp, which alone never forms a strong peak).
//  3. air_tissue_hu = midway between the two peaks. An edge blurred by the scanner's point-spread function
//     passes through the mean of the two plateau values exactly where the true step is (half maximum, the
//     50 % isovalue), for any symmetric blur; so the isosurface at the midpoint of the blurred HU field
//     lies on the true skin surface with sub-voxel accuracy, which a threshold chosen anywhere else does not.
//  4. Bone level: cortical bone is thin and strongly partial-volumed, so its voxels rarely form a peak; the
//     robust level is the bone_percentile-th percentile of the voxels in [bone_search_low_hu, metal_hu)
//     (bone up to about +1000 HU [Q]; metal such as the embedded lead is excluded so it cannot pull the level
//     up). tissue_bone_hu = midway between the soft-tissue peak and that level, for the same half-maximum
//     reason. With fewer than min_bone_voxels there, the nominal +1000 HU is used and `method` says so.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

struct ThresholdSuggestionOptions {
  double smoothing_sigma_hu = 10;    // Gaussian sigma of the histogram smoothing, HU, 0 … 200
  double air_search_low_hu = -1100;  // air peak search window, HU (air −1000, thesis ch. 4)
  double air_search_high_hu = -700;
  double tissue_search_low_hu = -100;  // soft-tissue peak search window, HU (soft tissue +40…+80)
  double tissue_search_high_hu = 300;
  double min_peak_prominence = 3;      // tissue peak height / mean count of the ramp between the peaks, >= 1
  double bone_search_low_hu = 300;     // bone population starts here, HU (bone up to about +1000)
  double metal_hu = 2500;              // voxels at or above are metal and ignored, HU
  double bone_percentile = 90;         // percentile of the bone population taken as the bone level, 50 … 100
  std::int64_t min_bone_voxels = 100;  // fewer bone voxels than this: use the nominal bone level
  double nominal_bone_hu = 1000;       // bone up to about +1000 HU (thesis ch. 4)
  std::string validate() const;
};

struct ThresholdSuggestion {
  double air_tissue_hu = 0;      // skin threshold, HU
  double tissue_bone_hu = 0;     // bone threshold, HU
  double air_peak_hu = 0;        // HU
  double tissue_peak_hu = 0;     // HU
  double bone_level_hu = 0;      // HU
  std::int64_t bone_voxels = 0;  // voxels in the bone population
  std::string method;            // how the values were found, in words
  nlohmann::json to_json() const;
};

// Throws ConfigError for bad options and InvalidInputError when there is no air peak or no soft-tissue
// peak, naming the HU range searched and what was found there.
ThresholdSuggestion suggest_thresholds(const Volume& volume, const ThresholdSuggestionOptions& options = {},
                                       const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
