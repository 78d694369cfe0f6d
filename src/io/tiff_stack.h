// TIFF stacks: one grayscale TIFF file per slice (typical micro-CT export), read with libtiff.
// The slices are either every .tif/.tiff file of a folder in natural order (slice2 before slice10), or
// the files a printf pattern names ("scan/slice_%04d.tif"), from index 0 or 1 upward until the first
// missing index. Accepted per file: SamplesPerPixel 1, MinIsBlack/MinIsWhite, 8- or 16-bit unsigned or
// signed integers, or 32-bit float; strips or tiles, any compression libtiff decodes.
// TIFF carries neither slice spacing nor orientation nor calibration:
//   spacing   = ReadOptions::spacing (mm; required),
//   direction = identity, origin = (0, 0, 0) (a warning says so),
//   HU        = ReadOptions::rescale_slope · value + rescale_intercept (defaults 1 and 0, with a warning).
// i runs along a TIFF row (left to right), j down the rows (top to bottom), k along the files.
#pragma once

#include <filesystem>

#include "core/progress.h"
#include "io/volume_reader.h"

namespace ivorybill::io {

// Reads the TIFF directories of every slice (no pixel data) and checks that all slices share one width,
// height and sample type and that the strips/tiles they declare lie within each file.
// Throws ConfigError (no load.spacing; a pattern with other than one %d conversion), InvalidInputError
// (no slices, unreadable or truncated file, RGB/palette/unsupported sample type, slices that differ,
// a missing index inside a pattern range or a missing number in a folder of numbered slices), IOError
// (missing folder).
VolumeHeader read_tiff_stack_header(const std::filesystem::path& folder_or_pattern, const ReadOptions& options);

// Header pass as above, memory check, then every slice decoded and converted to HU.
// Reports "read TIFF" progress once per slice.
ReadResult read_tiff_stack(const std::filesystem::path& folder_or_pattern, const ReadOptions& options,
                           const ProgressCallback& progress);

}  // namespace ivorybill::io
