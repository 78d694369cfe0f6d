// NRRD reader (teem's format, versions NRRD0001 ... NRRD0005): attached (.nrrd) or detached (.nhdr)
// header, raw or gzip encoding, little or big endian, byte skip / line skip, 3-D scalar volumes only.
// Geometry is returned in mm, LPS: RAS and LAS spaces are converted by flipping axes; a file without a
// space is assumed to be LPS (with a warning). Label maps (type uchar) are read by read_label_map().
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "io/volume_reader.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {

enum class NrrdEncoding { raw, gzip };

// Everything a NRRD header says that ivorybill uses, after validation.
struct NrrdHeader {
  std::filesystem::path header_file;
  int version = 0;  // the x of NRRD000x
  ScalarType type = ScalarType::int16;
  std::string type_name;  // as written ("short", "unsigned char", ...)
  std::array<std::int64_t, 3> sizes{0, 0, 0};
  NrrdEncoding encoding = NrrdEncoding::raw;
  bool big_endian = false;
  std::int64_t byte_skip = 0;       // -1: the data are the last bytes of the data file (raw only)
  std::int64_t line_skip = 0;       // lines skipped in the data file before byte skip
  std::filesystem::path data_file;  // header_file itself when the data are attached
  bool detached = false;
  std::uint64_t header_bytes = 0;  // attached: offset of the first data byte (after the blank line)
  std::string space;               // "left-posterior-superior", ... or "" when absent
  ImageGeometry geometry;          // mm, LPS
  std::string content;
  std::vector<std::pair<std::string, std::string>> key_values;  // key:=value lines, unescaped, in order
  std::vector<std::string> warnings;
};

// Parses and validates the header only (never the voxel data). Throws InvalidInputError naming the file,
// the field and the value for anything malformed or unsupported (a 2-D or 4-D file, ascii encoding, ...).
// A detached data file outside the header's folder is refused unless `allow_data_outside_header_folder`.
NrrdHeader parse_nrrd_header(const std::filesystem::path& file, bool allow_data_outside_header_folder = false);

// The header as read_volume() reports it (checks that the data file exists and, for raw data, its size).
VolumeHeader read_nrrd_header(const std::filesystem::path& file, const ReadOptions& options = {});

// Reads a NRRD volume into HU (ReadOptions rescale applied when set; NRRD stores no calibration).
ReadResult read_nrrd(const std::filesystem::path& file, const ReadOptions& options = {},
                     const ProgressCallback& progress = {});

// Reads a NRRD label map of type uchar (uint8) with its geometry (mm, LPS). Other types are an
// InvalidInputError naming the type. Memory is checked against ReadOptions::memory_limit_bytes.
LabelMap read_label_map(const std::filesystem::path& file, const ReadOptions& options = {},
                        const ProgressCallback& progress = {});

// NRRD "key:=value" escaping: backslash and newline become "\\" and "\n".
std::string nrrd_escape(const std::string& text);
std::string nrrd_unescape(const std::string& text);

}  // namespace ivorybill::io
