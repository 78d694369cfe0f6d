// MetaImage reader (.mha with the data attached, .mhd with ElementDataFile naming a data file), as ITK
// and VTK write it: ObjectType Image, NDims 3, one channel, raw or zlib-compressed (CompressedData True).
// Geometry is mm, LPS: ITK's MetaImage physical space is LPS, and TransformMatrix lists the direction
// of axis i, then of j, then of k (ITK MetaImageIO::ReadImageInformation: direction(ii) =
// TransformMatrix[3ii ... 3ii+2]), i.e. the columns of ImageGeometry::direction. AnatomicalOrientation
// (ITK writes "RAI" for an identity direction in LPS) is only checked against the matrix.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "io/volume_reader.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {

struct MetaImageHeader {
  std::filesystem::path header_file;
  ScalarType type = ScalarType::int16;
  std::string element_type;  // as written: "MET_SHORT", ...
  ImageGeometry geometry;    // mm, LPS
  bool big_endian = false;
  bool compressed = false;
  std::int64_t compressed_size = -1;  // CompressedDataSize, -1 when absent
  std::int64_t header_size = 0;       // HeaderSize: bytes skipped in the data file; -1 = data at the end
  std::filesystem::path data_file;    // header_file when LOCAL
  bool local = false;
  std::uint64_t data_offset = 0;  // LOCAL: first byte after the ElementDataFile line
  std::vector<std::string> warnings;
};

// Parses and validates the header only. Throws InvalidInputError naming the file, the key and the value.
// A data file outside the header's folder is refused unless `allow_data_outside_header_folder`.
MetaImageHeader parse_metaimage_header(const std::filesystem::path& file,
                                       bool allow_data_outside_header_folder = false);

VolumeHeader read_metaimage_header(const std::filesystem::path& file, const ReadOptions& options = {});

// Reads into HU (ReadOptions rescale applied when set; MetaImage stores no calibration).
ReadResult read_metaimage(const std::filesystem::path& file, const ReadOptions& options = {},
                          const ProgressCallback& progress = {});

}  // namespace ivorybill::io
