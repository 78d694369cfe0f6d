// NRRD writer: one attached-header .nrrd file (NRRD0004) that 3D Slicer, ITK and teem read, with
// space left-posterior-superior, space directions = direction columns × spacing (mm) and space origin
// (mm, LPS, centre of voxel 0). Written atomically (AtomicFileWriter) and streamed in chunks, so neither
// the encoded voxels nor the compressed output are ever held whole.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/image.h"

namespace ivorybill::io {

struct NrrdWriteOptions {
  bool gzip = true;    // encoding gzip (else raw)
  int gzip_level = 6;  // 0 ... 9; 6 is zlib's speed/size balance
  // Written as "key:=value" lines (newlines and backslashes escaped); keys must not contain ":=".
  std::vector<std::pair<std::string, std::string>> key_values;
  std::string content;  // the "content" field (one line); empty: no field
};

// CT volume, type short (int16 HU), little endian. Throws ConfigError for bad options, IOError when the
// file cannot be written.
void write_nrrd(const std::filesystem::path& path, const Volume& volume, const NrrdWriteOptions& options = {});
// Label map, type uchar.
void write_nrrd(const std::filesystem::path& path, const LabelMap& labels, const NrrdWriteOptions& options = {});

}  // namespace ivorybill::io
