#include "qa/slice_overlay.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "qa/png_image.h"
#include "qa_test_support.h"
#include "support/test_support.h"

namespace ivorybill::qa {
namespace {

using namespace ivorybill::qa::testing;

// A 40x30 slice, 0.5 mm pixels, mid-grey with a brighter square; the mask is that square, pixels
// [x0, x1) x [y0, y1).
struct SquareSlice {
  static constexpr int w = 40, h = 30, x0 = 10, x1 = 30, y0 = 8, y1 = 22;
  GraySlice slice{w, h, 0.5, 0.5, std::vector<std::uint8_t>(w* h, 90)};
  std::vector<std::uint8_t> mask = std::vector<std::uint8_t>(w * h, 0);
  SquareSlice() {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) slice.pixels[y * w + x] = 200, mask[y * w + x] = 1;
  }
};

TEST(SliceOverlay, SquareContourLiesOnTheSquareBoundaryInItsColour) {
  ivorybill::testing::ScratchDir dir;
  SquareSlice s;
  const glm::dvec3 red{1.0, 0.2, 0.2};
  SliceOverlayOptions options;
  SliceOverlayLayout L = write_slice_overlay_png(s.slice, {{s.mask, red, "skin"}}, dir / "slice.png",
                                                 "slice 12 of 30, window L 400 W 2000", options);
  keep_for_viewing(dir / "slice.png");
  RgbImage im = read_png(dir / "slice.png");
  ASSERT_EQ(im.width, L.png_width);
  ASSERT_EQ(im.height, L.png_height);
  EXPECT_GE(std::max(L.slice_width, L.slice_height), options.min_long_side_px) << "small slices are upscaled";
  EXPECT_EQ(L.slice_width, 640);
  EXPECT_EQ(L.slice_height, 480);

  const Rgb8 c = to_rgb8(red);
  const double px_per_voxel = 0.5 / L.mm_per_px;  // 16
  // Square boundary in picture pixels.
  const double bx0 = L.slice_left + s.x0 * px_per_voxel, bx1 = L.slice_left + s.x1 * px_per_voxel;
  const double by0 = L.slice_top + s.y0 * px_per_voxel, by1 = L.slice_top + s.y1 * px_per_voxel;
  int on_left = 0, on_right = 0, on_top = 0, on_bottom = 0, stray = 0;
  for (int y = L.slice_top; y < L.slice_top + L.slice_height; ++y)
    for (int x = L.slice_left; x < L.slice_left + L.slice_width; ++x) {
      if (im.at(x, y) != c) continue;
      const double cx = x + 0.5, cy = y + 0.5;
      const bool inside = cx > bx0 && cx < bx1 && cy > by0 && cy < by1;
      const double band = options.contour_px + 0.01;
      const bool near_edge = cx - bx0 < band || bx1 - cx < band || cy - by0 < band || by1 - cy < band;
      if (!inside || !near_edge) {
        ++stray;
        continue;
      }
      on_left += cx - bx0 < band, on_right += bx1 - cx < band, on_top += cy - by0 < band, on_bottom += by1 - cy < band;
    }
  EXPECT_EQ(stray, 0) << "outline pixels away from the square's boundary";
  // Every side fully outlined: side length in pixels times the band width (corners counted on two sides).
  const int side_x = static_cast<int>(std::lround(bx1 - bx0)), side_y = static_cast<int>(std::lround(by1 - by0));
  EXPECT_EQ(on_top, side_x * options.contour_px);
  EXPECT_EQ(on_bottom, side_x * options.contour_px);
  EXPECT_EQ(on_left, side_y * options.contour_px);
  EXPECT_EQ(on_right, side_y * options.contour_px);
  // The slice itself is drawn: the square's inside is its grey value.
  EXPECT_EQ(im.at(static_cast<int>((bx0 + bx1) / 2), static_cast<int>((by0 + by1) / 2)), (Rgb8{200, 200, 200}));
}

TEST(SliceOverlay, NestedMasksKeepTheirOwnColours) {
  ivorybill::testing::ScratchDir dir;
  SquareSlice s;
  std::vector<std::uint8_t> inner(s.w * s.h, 0);
  for (int y = 12; y < 18; ++y)
    for (int x = 16; x < 24; ++x) inner[y * s.w + x] = 1;
  const glm::dvec3 skin{0.95, 0.35, 0.45}, bone{0.2, 0.8, 1.0};
  write_slice_overlay_png(s.slice, {{s.mask, skin, "skin"}, {inner, bone, "bone"}}, dir / "nested.png", "nested");
  keep_for_viewing(dir / "nested.png");
  RgbImage im = read_png(dir / "nested.png");
  EXPECT_GT(fraction_of(im, to_rgb8(skin)), 0.005);
  EXPECT_GT(fraction_of(im, to_rgb8(bone)), 0.002);
}

TEST(SliceOverlay, AnisotropicPixelsKeepTheirShapeInMm) {
  ivorybill::testing::ScratchDir dir;
  GraySlice g{20, 20, 1.0, 2.0, std::vector<std::uint8_t>(400, 128)};
  SliceOverlayLayout L = write_slice_overlay_png(g, {}, dir / "aniso.png", "");
  EXPECT_NEAR(static_cast<double>(L.slice_height) / L.slice_width, 2.0, 0.01);
}

TEST(SliceOverlay, SizeMismatchIsInvalidInput) {
  ivorybill::testing::ScratchDir dir;
  SquareSlice s;
  std::vector<std::uint8_t> short_mask(10, 1);
  EXPECT_THROW(write_slice_overlay_png(s.slice, {{short_mask, {1, 0, 0}, "skin"}}, dir / "x.png", ""),
               InvalidInputError);
  GraySlice empty;
  EXPECT_THROW(write_slice_overlay_png(empty, {}, dir / "y.png", ""), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
}  // namespace ivorybill::qa
