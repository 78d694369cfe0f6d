// Differences between two renders of the same size, as numbers and as a picture on a "yellow scale"
// (thesis fig. 6.22): black where the pictures agree, rising through dark yellow to bright yellow, white at
// the largest difference (or at a given full scale). The difference of a pixel is the largest of its three
// channel differences |a - b|, in 8-bit levels 0..255, so a change of hue alone still shows.
#pragma once

#include <filesystem>

#include "core/error.h"
#include "qa/png_image.h"

namespace ivorybill::qa {

struct ImageDifference {
  double mean_abs = 0;            // mean over pixels of the per-pixel difference, levels 0..255
  double max_abs = 0;             // largest per-pixel difference, levels 0..255
  double fraction_differing = 0;  // pixels with any channel differing by more than `tolerance`, 0..1
};

// Throws InvalidInputError when the sizes differ (naming both) or tolerance is outside [0, 255].
ImageDifference compare_images(const RgbImage& a, const RgbImage& b, int tolerance = 0);

// The yellow-scale colour of a difference `d` (levels) for a full scale `full_scale` (levels, > 0):
// black at 0, yellow (r = g, b = 0) brightening up to 80 % of full scale, then towards white at full scale
// and above.
Rgb8 yellow_scale(int d, int full_scale);

// The yellow-scale picture of |a - b|. Pixels within `tolerance` are black (they count as equal);
// full_scale 0 means the largest difference (all black when the pictures are equal).
RgbImage difference_image(const RgbImage& a, const RgbImage& b, int tolerance = 0, int full_scale = 0);

// Reads both PNGs, writes the yellow-scale picture to out_png (atomic) and returns the numbers.
// Throws IOError for unreadable files, InvalidInputError for different sizes or arguments outside [0, 255].
ImageDifference write_difference_png(const std::filesystem::path& a_png, const std::filesystem::path& b_png,
                                     const std::filesystem::path& out_png, int tolerance = 0, int full_scale = 0);

}  // namespace ivorybill::qa
