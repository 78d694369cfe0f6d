// Raw voxels described by a small JSON sidecar: `scan.raw` with `scan.raw.json` (preferred) or `scan.json`:
//   {"dims": [i, j, k], "spacing": [mm, mm, mm], "origin": [mm LPS x3], "direction": [9 numbers: the unit
//    LPS directions of the i, j and k axes, one after the other], "scalar_type": "int16",
//    "endian": "little", "header_bytes": 0, "rescale_slope": 1, "rescale_intercept": 0}
// dims, spacing and scalar_type are required (spacing may come from ReadOptions::spacing instead), the
// rest default as shown (origin 0, direction identity). Unknown keys and wrong types are errors naming
// the key (with the nearest valid key suggested), as for every ivorybill config.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "core/image.h"
#include "core/progress.h"
#include "io/volume_reader.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {

struct RawSidecar {
  std::filesystem::path raw_file;
  std::filesystem::path json_file;
  ImageGeometry geometry;  // mm, LPS
  ScalarType type = ScalarType::int16;
  bool big_endian = false;
  std::uint64_t header_bytes = 0;                          // bytes before the voxels in the raw file
  std::optional<double> rescale_slope, rescale_intercept;  // as given in the sidecar
};

// The sidecar of a raw file: `<file>.json` if it exists, else the file name with its extension replaced
// by .json; std::nullopt when neither exists.
std::optional<std::filesystem::path> find_raw_sidecar(const std::filesystem::path& raw_file);

// Parses and validates the sidecar. Throws InvalidInputError naming the sidecar, the key and the value,
// IOError when there is no sidecar.
RawSidecar parse_raw_sidecar(const std::filesystem::path& raw_file, const ReadOptions& options = {});

VolumeHeader read_raw_header(const std::filesystem::path& raw_file, const ReadOptions& options = {});

// HU = slope * stored + intercept with the sidecar's values, else ReadOptions', else 1 and 0.
ReadResult read_raw(const std::filesystem::path& raw_file, const ReadOptions& options = {},
                    const ProgressCallback& progress = {});

}  // namespace ivorybill::io
