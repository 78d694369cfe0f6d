// HU windowing (thesis ch. 4): an 8-bit image of one slice of a CT volume for display, and the matching
// slice of a label map so that mask contours can be drawn over it.
//
// Window definition (thesis ch. 4 [Q]; DICOM PS3.3 C.11.2.1.2; docs/references.md): level WL is the centre HU
// and width WW the span; HU <= WL − WW/2 maps to 0 (black), HU >= WL + WW/2 to 255 (white), linear (rounded) in
// between.
//
// Slice layout, in voxel index space (the direction matrix is not applied: for a scan stored in the usual
// LPS order, i -> patient left, j -> posterior, k -> superior, this gives the radiological views):
//   axial    (fixed k): x runs along +i, y (rows, top to bottom) along +j  -> anterior (j = 0) at the top
//   coronal  (fixed j): x runs along +i, y along −k                       -> superior (k = nk − 1) at the top
//   sagittal (fixed i): x runs along +j, y along −k                       -> superior at the top
// Pixels are row-major, row 0 at the top; spacing_x_mm / spacing_y_mm are the voxel spacings along the
// volume axes that x and y follow (anisotropic scans give non-square pixels).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"

namespace ivorybill::volume {

enum class SliceAxis { axial /*fixed k*/, coronal /*fixed j*/, sagittal /*fixed i*/ };

// Name used in messages and file names: "axial", "coronal", "sagittal".
const char* slice_axis_name(SliceAxis axis);

struct WindowOptions {
  double level_hu = 40;   // WL, HU: window centre (default: soft tissue +40, thesis ch. 4)
  double width_hu = 400;  // WW, HU: window span, > 0
  std::string validate() const;
};

struct Slice8 {
  int width = 0, height = 0;                  // pixels along x and y
  double spacing_x_mm = 1, spacing_y_mm = 1;  // mm per pixel along x and y
  std::vector<std::uint8_t> pixels;           // width * height, row-major, row 0 at the top
};

// Width, height and pixel spacing of a slice along `axis` of an image with this geometry (layout above).
Slice8 slice_layout(const ImageGeometry& geometry, SliceAxis axis);

// The windowed 8-bit slice `index` (voxel index along the fixed axis). Throws ConfigError for bad
// options, InvalidInputError for an index outside the volume.
Slice8 window_slice(const Volume& volume, SliceAxis axis, std::int64_t index, const WindowOptions& options);

// The label values of slice `index`, in exactly the pixel layout of window_slice (same width, height, order).
std::vector<std::uint8_t> extract_label_slice(const LabelMap& labels, SliceAxis axis, std::int64_t index);

}  // namespace ivorybill::volume
