// NIfTI-1 reader: single-file .nii and gzip-compressed .nii.gz (magic "n+1"), either byte order.
// NIfTI's world frame is RAS; volumes are returned in LPS (x and y negated) and mm. The orientation
// comes from the sform when sform_code > 0, else from the qform when qform_code > 0, else pixdim only
// (ANALYZE-style, with a warning) — the order nibabel's get_best_affine uses. HU = scl_slope * stored +
// scl_inter, with scl_slope 0 (or not finite) meaning no scaling (NIfTI-1 standard, scl_slope comment).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "io/volume_reader.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {

struct NiftiHeader {
  std::filesystem::path file;
  bool gzip = false;
  bool swapped = false;  // header (and data) in the other byte order
  int datatype = 0;      // NIfTI datatype code
  ScalarType type = ScalarType::int16;
  ImageGeometry geometry;        // mm, LPS
  std::uint64_t vox_offset = 0;  // bytes before the voxel data (in the decompressed stream for .nii.gz)
  double slope = 1.0, intercept = 0.0;
  int qform_code = 0, sform_code = 0;
  std::vector<std::string> warnings;
};

// Parses the 348-byte header (inflating only its first bytes for .nii.gz).
NiftiHeader parse_nifti_header(const std::filesystem::path& file);

VolumeHeader read_nifti_header(const std::filesystem::path& file, const ReadOptions& options = {});

// Reads into HU with the file's scl_slope / scl_inter; ReadOptions rescale is used only when the file
// has no scaling (scl_slope 0), since NIfTI carries its own calibration.
ReadResult read_nifti(const std::filesystem::path& file, const ReadOptions& options = {},
                      const ProgressCallback& progress = {});

}  // namespace ivorybill::io
