#include "volume/window.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

// 3 x 4 x 5 voxels whose value is their linear index (0 … 59), so every pixel names its voxel.
template <class T>
Image<T> indexed_image() {
  Image<T> img;
  img.geometry.dims = {3, 4, 5};
  img.geometry.spacing = {0.25, 0.5, 2.0};
  for (int n = 0; n < 60; ++n) img.voxels.push_back(static_cast<T>(n));
  return img;
}

TEST(Window, MapsLevelWidthLinearlyAndClamps) {
  Volume v;
  v.geometry.dims = {6, 1, 1};
  v.voxels = {-1000, -160, 40, 240, 1000, -60};
  const Slice8 s = window_slice(v, SliceAxis::axial, 0, {40, 400});
  ASSERT_EQ(s.pixels.size(), 6u);
  EXPECT_EQ(s.pixels[0], 0);    // below WL − WW/2
  EXPECT_EQ(s.pixels[1], 0);    // exactly WL − WW/2
  EXPECT_EQ(s.pixels[2], 128);  // centre: 127.5 rounded
  EXPECT_EQ(s.pixels[3], 255);  // exactly WL + WW/2
  EXPECT_EQ(s.pixels[4], 255);  // above
  EXPECT_EQ(s.pixels[5], 64);   // a quarter: 63.75
}

// level 127.5, width 255 maps HU h in 0 … 255 to pixel h, so window_slice pixels read back voxel indices.
TEST(Window, SliceLayoutPerAxisMatchesLabelSlice) {
  const Volume v = indexed_image<std::int16_t>();
  const LabelMap l = indexed_image<std::uint8_t>();
  const auto& g = v.geometry;
  struct Case {
    SliceAxis axis;
    std::int64_t index;
    int width, height;
    double sx, sy;
  };
  for (const Case& c : {Case{SliceAxis::axial, 2, 3, 4, 0.25, 0.5}, Case{SliceAxis::coronal, 1, 3, 5, 0.25, 2.0},
                        Case{SliceAxis::sagittal, 2, 4, 5, 0.5, 2.0}}) {
    const Slice8 s = window_slice(v, c.axis, c.index, {127.5, 255});
    const std::vector<std::uint8_t> labels = extract_label_slice(l, c.axis, c.index);
    ASSERT_EQ(s.width, c.width) << slice_axis_name(c.axis);
    ASSERT_EQ(s.height, c.height);
    EXPECT_DOUBLE_EQ(s.spacing_x_mm, c.sx);
    EXPECT_DOUBLE_EQ(s.spacing_y_mm, c.sy);
    ASSERT_EQ(labels, s.pixels);
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        std::size_t expected = 0;
        if (c.axis == SliceAxis::axial) expected = g.linear_index(x, y, c.index);
        if (c.axis == SliceAxis::coronal) expected = g.linear_index(x, c.index, g.dims[2] - 1 - y);  // superior up
        if (c.axis == SliceAxis::sagittal) expected = g.linear_index(c.index, x, g.dims[2] - 1 - y);
        EXPECT_EQ(s.pixels[y * s.width + x], expected) << slice_axis_name(c.axis) << " x " << x << " y " << y;
      }
  }
}

TEST(Window, RejectsBadOptionsAndIndex) {
  const Volume v = indexed_image<std::int16_t>();
  EXPECT_FALSE((WindowOptions{40, 0}.validate().empty()));
  EXPECT_THROW(window_slice(v, SliceAxis::axial, 0, {40, -1}), ConfigError);
  EXPECT_THROW(window_slice(v, SliceAxis::axial, 5, {}), InvalidInputError);  // k is 0 … 4
  EXPECT_THROW(window_slice(v, SliceAxis::sagittal, -1, {}), InvalidInputError);
  EXPECT_THROW(extract_label_slice(indexed_image<std::uint8_t>(), SliceAxis::coronal, 4), InvalidInputError);
  try {
    window_slice(v, SliceAxis::coronal, 9, {});
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("coronal slice index 9 is outside the image (0 … 3)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ivorybill::volume
