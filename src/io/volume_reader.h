// Reading CT volumes: one entry point for every format ivorybill accepts. Each reader gives one Volume
// in Hounsfield units with spacing (mm), origin and direction (LPS), and checks the sizes a header declares
// against the file and against the memory available *before* allocating voxel memory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::io {

enum class VolumeFormat { automatic, nrrd, metaimage, nifti, vti, dicom, tiff, raw };

std::string to_string(VolumeFormat format);
// "auto", "nrrd", "metaimage", "nifti", "vti", "dicom", "tiff", "raw"; throws ConfigError otherwise.
VolumeFormat parse_volume_format(const std::string& name);
// The format a path names: by extension, by folder contents (DICOM or TIFF), "%" pattern -> tiff.
// Throws InvalidInputError when it cannot tell.
VolumeFormat detect_volume_format(const std::filesystem::path& path);

struct ReadOptions {
  VolumeFormat format = VolumeFormat::automatic;
  // DICOM: the SeriesInstanceUID to read when the folder holds several series ("" = the only one).
  std::string series_uid;
  // mm; replaces the file's spacing. Required for TIFF stacks, which carry no slice spacing.
  std::optional<glm::dvec3> spacing;
  // HU = slope * stored value + intercept, for formats without a calibration of their own (TIFF, raw
  // without sidecar values). DICOM and NIfTI use the slope and intercept stored in the file.
  std::optional<double> rescale_slope;
  std::optional<double> rescale_intercept;
  // Write the stored values themselves, not HU: voxel = stored value + an offset that fits the stored type
  // into int16 exactly (−32768 for uint16, 0 for int8, uint8 and int16), and VolumeHeader::rescale_slope /
  // rescale_intercept say so (1 and the offset). For calibrating a scan from its own values without losing
  // any (io/stored_value_read.h). Stored types of more than 16 bits and DICOM series (whose rescale may
  // change per slice) are a ConfigError.
  bool keep_stored_values = false;
  // Refuse volumes whose reading would need more than this many bytes; 0 = available_memory_bytes().
  std::uint64_t memory_limit_bytes = 0;
  // NRRD "data file" and MetaImage ElementDataFile may name a file outside the header's own folder (or
  // reach one through a symlink). Off: such a header is refused (io/reader_support.h, docs/security.md).
  bool allow_data_outside_header_folder = false;
};

struct VolumeHeader {
  std::filesystem::path path;  // what the user named (file, folder or pattern)
  VolumeFormat format = VolumeFormat::automatic;
  ImageGeometry geometry;   // as the volume will be returned (mm, LPS)
  std::string scalar_type;  // stored type: "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"
  int bytes_per_voxel = 0;  // of the stored type
  bool compressed = false;  // gzip/zlib or a compressed DICOM transfer syntax
  std::uint64_t file_bytes = 0;              // sum over every file that holds voxel data
  std::vector<std::filesystem::path> files;  // files that hold voxel data (DICOM: sorted slices)
  double rescale_slope = 1.0;                // stored -> HU, as the reader will apply it
  double rescale_intercept = 0.0;
  std::string description;  // one line for humans: series UID and description, modality, ...
};

struct ReadResult {
  Volume volume;  // HU
  VolumeHeader header;
  std::vector<std::string> warnings;  // things the user should know (assumed orientation, clamping, ...)
};

// Reads headers only, never voxel data: fast enough for `ivorybill plan` on any size (target < 1 s).
VolumeHeader read_volume_header(const std::filesystem::path& path, const ReadOptions& options = {});

// Peak bytes read_volume() needs for this header: the int16 result plus any stored-type or compressed
// buffers held at the same time.
std::uint64_t estimate_read_peak_bytes(const VolumeHeader& header);

// Reads the volume. Throws InvalidInputError (malformed data, naming the file, field, value and limit),
// IOError (file system), ResourceError (memory), ConfigError (options that do not fit the data).
ReadResult read_volume(const std::filesystem::path& path, const ReadOptions& options = {},
                       const ProgressCallback& progress = {});

}  // namespace ivorybill::io
