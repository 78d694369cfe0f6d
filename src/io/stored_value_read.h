// Reading a volume so that it can be calibrated to HU from its own values afterwards without losing any:
// integer stored types of at most 16 bits keep their stored values exactly (a uint16 40000 is neither
// clamped nor wrapped: it is held as 40000 − 32768 in the int16 voxels), in the one int16 copy of the volume
// that the HU result will be; the conversion to HU then happens in place. Wider stored types and DICOM series
// are read through the file's own rescale, rounded to int16, as read_volume does.
#pragma once

#include <filesystem>

#include "core/progress.h"
#include "io/volume_reader.h"

namespace ivorybill::io {

struct StoredValueRead {
  ReadResult read;  // voxels hold codes (below); header.rescale_slope/intercept: the file's stored -> value map
  // value = file_slope * stored + file_intercept: the file's own rescale or load.rescale_* (1 and 0 when neither).
  double file_slope = 1.0, file_intercept = 0.0;
  bool lossless = false;  // codes are stored values + code_offset; else they are the values rounded to integers
  int code_offset = 0;
  // value = value_slope() * code + value_intercept()
  double value_slope() const { return lossless ? file_slope : 1.0; }
  double value_intercept() const { return lossless ? file_intercept - file_slope * code_offset : 0.0; }
  double stored_of_value(double value) const { return (value - file_intercept) / file_slope; }
};

// As read_volume, with the stored values kept where the stored type allows. InvalidInputError when the
// file's rescale slope is not finite and > 0 (its values could not be ordered for a calibration).
StoredValueRead read_volume_values(const std::filesystem::path& path, const ReadOptions& options = {},
                                   const ProgressCallback& progress = {});

// Replaces every code in place by HU = round(slope * value + intercept) and sets the header's rescale to the
// resulting stored -> HU map. InvalidInputError naming the file, the voxel, its stored value and the HU when
// an HU falls outside int16.
void convert_values_to_hu(StoredValueRead& read, double slope, double intercept);

}  // namespace ivorybill::io
