// One windowed CT slice with the outlines of segmentation masks drawn on it (skin, bone, later feathers
// and metal), a millimetre scale bar and a caption, as a PNG. Drawn without a display (raster_canvas.h).
// The slice comes in as plain 8-bit pixels so qa does not depend on src/volume (which windows HU -> 8 bit).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::qa {

struct GraySlice {
  int width = 0, height = 0;                      // pixels
  double spacing_x_mm = 1.0, spacing_y_mm = 1.0;  // pixel size, mm
  std::vector<std::uint8_t> pixels;               // width*height, row 0 = top, already windowed
};

struct MaskOverlay {
  std::vector<std::uint8_t> mask;  // width*height like the slice, 0 = outside, nonzero = inside
  glm::dvec3 rgb{1, 0, 0};         // outline colour, 0..1
  std::string name;                // legend text ("skin", "bone")
};

struct SliceOverlayOptions {
  int min_long_side_px = 640;   // small slices are upscaled (nearest neighbour) until the longer side reaches this
  int max_long_side_px = 1600;  // and large ones downsampled to at most this
  int contour_px = 2;           // outline thickness in output pixels, drawn just inside each mask
  bool scale_bar = true;        // in mm, bottom-left of the slice
  std::string validate() const;
};

// Where the slice landed in the PNG, for callers (and tests) that map voxels to picture pixels.
struct SliceOverlayLayout {
  int png_width = 0, png_height = 0;
  int slice_left = 0, slice_top = 0;      // top-left of the drawn slice in the PNG
  int slice_width = 0, slice_height = 0;  // drawn size, pixels
  double mm_per_px = 1.0;                 // output pixels are square in mm
};

// Throws InvalidInputError when sizes disagree, IOError when the PNG cannot be written.
SliceOverlayLayout write_slice_overlay_png(const GraySlice& slice, const std::vector<MaskOverlay>& overlays,
                                           const std::filesystem::path& png, const std::string& caption,
                                           const SliceOverlayOptions& options = {});

}  // namespace ivorybill::qa
