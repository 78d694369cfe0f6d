// Local thickness of thin structures that a binary mask cannot see: feather vanes (0.3 mm) and the
// patagium (1.2 mm) are both "one voxel thick" in a 1.04 × 1.04 × 1.667 mm mask, but their partial-volume
// HU differ (docs/phantom.md). The thickness at a voxel is the line integral of the fill fraction
//   f = clamp((HU − air_hu) / (tissue_hu − air_hu), 0, 1)
// over a window of ±window_mm along 13 directions (3 axes, 6 face diagonals, 4 body diagonals), in mm of
// material crossed; across a sheet of thickness T the integral along its normal is T (the PSF blur
// moves material but conserves its integral), along other directions T / cos(angle). The minimum over
// directions is the sheet thickness (within ~10% for a normal between the sampled directions).
// `cross_mm`, the minimum over directions at least 70° from the minimising one, tells rods (thin in two
// directions: cross ≈ diameter) from sheets (cross ≥ T / cos 45° ≈ 1.4 T, and ≥ 2 × window inside a
// wide sheet). Lines are sampled every half of the smallest voxel spacing with trilinear interpolation of
// f, in mm along the physical direction (anisotropic spacing honoured): voxel-spaced samples (prefix sums
// along grid lines) alias a blurred 1 mm sheet along a body diagonal, 2.2 mm per step at the sample
// spacing, by up to ~40%. Only voxels near the mask boundary are measured (a background voxel among their
// 26 neighbours or at a window end), in parallel over slices, so the cost follows the surface, not the
// volume: 0.3 s on the sample phantom, ~2 s at half the thesis resolution (2 cores).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

struct LocalThicknessOptions {
  double air_hu = -1000;    // HU of fill fraction 0 (the air level: histogram air peak), HU
  double tissue_hu = 60;    // HU of fill fraction 1 (the soft-tissue peak), HU; > air_hu
  double window_mm = 3.0;   // half-length of each line window, mm; thicknesses are capped at 2 × window_mm
  std::string validate() const;  // "" when valid, else what is wrong
};

// One mask voxel near the mask boundary (within the window of a background voxel along some direction).
struct ThicknessSample {
  std::int64_t index = 0;  // linear index in the mask's grid
  float min_mm = 0;        // minimum over the 13 directions of the line integral, mm
  float cross_mm = 0;      // minimum over directions >= 70° from the minimising one, mm
  std::uint8_t direction = 0;  // the minimising direction, 0 … 12 (see thickness_direction)
};

struct LocalThickness {
  ImageGeometry grid;                   // the mask's grid
  double window_mm = 0;                 // every voxel not listed is at least 2 × window_mm thick
  std::vector<ThicknessSample> samples; // increasing index; mask voxels near the boundary only
  // Dense copies on the mask's grid (tests, pictures): mask voxels not listed get 2 × window_mm, others 0.
  Image<float> min_image(const LabelMap& mask) const;
  Image<float> cross_image(const LabelMap& mask) const;
};

// The 13 sampling directions in voxel steps (i, j, k), each with a non-negative first nonzero component.
std::array<std::array<int, 3>, 13> thickness_directions();

// Thickness of every nonzero voxel of `mask` near its boundary. `mask` may be a crop of the volume's grid
// (same spacing and direction; origin on a voxel of the volume); HU outside the volume count as air.
// Throws ConfigError for bad options, InvalidInputError when the grids do not line up.
LocalThickness local_thickness(const Volume& hu, const LabelMap& mask, const LocalThicknessOptions& options,
                               const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
