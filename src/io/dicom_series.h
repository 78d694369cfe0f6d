// DICOM series: one folder of single-frame image files (CT, micro-CT, MR ...), read with GDCM.
// Slices are sorted by ImagePositionPatient projected on the slice normal (row direction × column
// direction of ImageOrientationPatient), never by file name, InstanceNumber or SliceLocation.
// The volume's geometry is mm, LPS (DICOM patient coordinates are LPS already):
//   origin    = ImagePositionPatient of the first slice in sorted order (centre of voxel 0),
//   direction = columns (row direction, column direction, normal),
//   spacing   = (column spacing, row spacing, median distance between consecutive slices).
// Voxels are HU = RescaleSlope · stored value + RescaleIntercept, each slice with its own values.
#pragma once

#include <filesystem>

#include "core/progress.h"
#include "io/volume_reader.h"

namespace ivorybill::io {

// Reads only the header tags of every file in `folder` (no pixel data): picks the series
// (options.series_uid, or the only one), sorts and checks the slices, and returns the geometry the volume
// will have. `header.files` are the slice files in sorted order.
// Throws InvalidInputError (no DICOM file, duplicated positions, missing slices, non-uniform spacing,
// slices of different size or orientation, truncated files, multi-frame files), ConfigError (several
// series and no series_uid, or a series_uid that is not present), IOError (folder not readable).
VolumeHeader read_dicom_series_header(const std::filesystem::path& folder, const ReadOptions& options);

// Header pass as above, memory check, then the pixel data of each slice through gdcm::ImageReader
// (compressed transfer syntaxes included). Reports "read DICOM" progress once per slice.
ReadResult read_dicom_series(const std::filesystem::path& folder, const ReadOptions& options,
                             const ProgressCallback& progress);

}  // namespace ivorybill::io
