// VTK XML image data (.vti) reader. The XML header is parsed here first (WholeExtent, Origin, Spacing,
// Direction, the point-data scalar type, and for uncompressed appended data the byte counts), so size and
// memory checks happen before VTK allocates anything; vtkXMLImageDataReader then reads the voxels, with its
// errors turned into InvalidInputError instead of console output. VTK images carry no anatomical frame:
// ivorybill reads and writes them as mm, LPS. Physical point = Origin + Direction · (Spacing ⊙ index) with
// Direction written row-major (vtkImageData::GetDirectionMatrix), so its columns are the i, j, k axes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "io/volume_reader.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {

struct VtiHeader {
  std::filesystem::path file;
  std::array<std::int64_t, 6> whole_extent{};  // i0 i1 j0 j1 k0 k1
  ImageGeometry geometry;                      // mm, LPS; origin is the centre of voxel (i0, j0, k0)
  ScalarType type = ScalarType::int16;
  std::string vtk_type;    // "Int16", ...
  std::string array_name;  // the point-data array that holds the voxels
  std::string format;      // DataArray format: "appended", "binary" or "ascii"
  bool compressed = false;
  bool big_endian = false;
};

// Parses the XML header (the first MiB of the file at most, never the voxel data).
VtiHeader parse_vti_header(const std::filesystem::path& file);

VolumeHeader read_vti_header(const std::filesystem::path& file, const ReadOptions& options = {});

// Reads into HU (ReadOptions rescale applied when set; VTI stores no calibration).
ReadResult read_vti(const std::filesystem::path& file, const ReadOptions& options = {},
                    const ProgressCallback& progress = {});

// Peak bytes of read_vti: VTK's buffer of the stored type, the int16 result, and compressed blocks.
std::uint64_t vti_read_peak_bytes(const VolumeHeader& header);

}  // namespace ivorybill::io
