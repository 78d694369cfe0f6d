#include "io/stored_value_read.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "io/reader_support.h"

namespace ivorybill::io {

StoredValueRead read_volume_values(const std::filesystem::path& path, const ReadOptions& options,
                                   const ProgressCallback& progress) {
  const VolumeFormat format = options.format == VolumeFormat::automatic ? detect_volume_format(path) : options.format;
  StoredValueRead r;
  if (format == VolumeFormat::dicom) {
    r.read = read_volume(path, options, progress);
    r.file_slope = r.read.header.rescale_slope;
    r.file_intercept = r.read.header.rescale_intercept;
    return r;
  }
  const VolumeHeader header = read_volume_header(path, options);
  r.file_slope = header.rescale_slope;
  r.file_intercept = header.rescale_intercept;
  const std::string& t = header.scalar_type;
  if (t == "int8" || t == "uint8" || t == "int16" || t == "uint16") {
    if (!(std::isfinite(r.file_slope) && r.file_slope > 0 && std::isfinite(r.file_intercept)))
      throw InvalidInputError(
          fmt::format("{}: the rescale is value = {} * stored + {}; calibrating from the values "
                      "needs a finite slope > 0 and a finite intercept",
                      path.string(), r.file_slope, r.file_intercept));
    ReadOptions keep = options;
    keep.keep_stored_values = true;
    r.read = read_volume(path, keep, progress);
    r.lossless = true;
    r.code_offset = stored_value_offset(t, path);
    r.read.header.rescale_slope = r.file_slope;
    r.read.header.rescale_intercept = r.file_intercept;
  } else {
    r.read = read_volume(path, options, progress);
  }
  return r;
}

void convert_values_to_hu(StoredValueRead& r, double slope, double intercept) {
  const double a = slope * r.value_slope(), b = slope * r.value_intercept() + intercept;
  if (!(std::isfinite(a) && std::isfinite(b)))
    throw ConfigError(
        fmt::format("{}: HU = {} * value + {} is not a finite map", r.read.header.path.string(), slope, intercept));
  r.read.header.rescale_slope = slope * r.file_slope;
  r.read.header.rescale_intercept = slope * r.file_intercept + intercept;
  if (a == 1.0 && b == 0.0) return;
  constexpr double lo = std::numeric_limits<std::int16_t>::min(), hi = std::numeric_limits<std::int16_t>::max();
  std::vector<std::int16_t>& v = r.read.volume.voxels;
  for (std::size_t n = 0; n < v.size(); ++n) {
    const double hu = std::nearbyint(a * v[n] + b);
    if (hu < lo || hu > hi) {
      const double stored = r.lossless ? v[n] - r.code_offset : r.stored_of_value(v[n]);
      throw InvalidInputError(fmt::format(
          "{}: voxel {} holds {:.6g} which the calibration HU = {:.6g} * value {:+.6g} maps to {} HU; HU must lie "
          "within {} ... {}",
          r.read.header.path.string(), n, stored, slope, intercept, hu, lo, hi));
    }
    v[n] = static_cast<std::int16_t>(hu);
  }
}

}  // namespace ivorybill::io
