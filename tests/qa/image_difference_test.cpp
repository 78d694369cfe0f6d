#include "qa/image_difference.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::qa {
namespace {

// A picture with some structure, so "equal" is not trivially a flat colour.
RgbImage gradient(int w, int h) {
  RgbImage im(w, h, {});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      im.set(x, y, {static_cast<std::uint8_t>(x * 255 / w), static_cast<std::uint8_t>(y * 255 / h), 90});
  return im;
}

bool yellowish(Rgb8 c) { return c.r > 100 && c.r == c.g && c.b < 30; }

TEST(ImageDifference, IdenticalImagesGiveZeroAndBlack) {
  ivorybill::testing::ScratchDir dir;
  const RgbImage a = gradient(120, 80);
  write_png(a, dir / "a.png");
  write_png(a, dir / "b.png");
  ImageDifference d = write_difference_png(dir / "a.png", dir / "b.png", dir / "diff.png");
  EXPECT_EQ(d.mean_abs, 0);
  EXPECT_EQ(d.max_abs, 0);
  EXPECT_EQ(d.fraction_differing, 0);
  const RgbImage out = read_png(dir / "diff.png");
  ASSERT_EQ(out.width, 120);
  ASSERT_EQ(out.height, 80);
  EXPECT_EQ(ivorybill::qa::testing::fraction_of(out, {0, 0, 0}), 1.0);
}

TEST(ImageDifference, ChangedBlockIsCountedExactlyAndLitYellow) {
  ivorybill::testing::ScratchDir dir;
  const RgbImage a = gradient(100, 50);
  RgbImage b = a;
  // A 20x10 block with the red channel up by 100 (the gradient's red is at most 252 - 100 there).
  for (int y = 20; y < 30; ++y)
    for (int x = 40; x < 60; ++x) {
      Rgb8 c = b.at(x, y);
      c.r = static_cast<std::uint8_t>(c.r + 100);
      b.set(x, y, c);
    }
  // And one pixel off by 2, within a tolerance of 2.
  b.set(5, 5, {static_cast<std::uint8_t>(a.at(5, 5).r + 2), a.at(5, 5).g, a.at(5, 5).b});
  write_png(a, dir / "a.png");
  write_png(b, dir / "b.png");
  ImageDifference d = write_difference_png(dir / "a.png", dir / "b.png", dir / "diff.png", 2, 200);
  ivorybill::qa::testing::keep_for_viewing(dir / "diff.png");
  EXPECT_DOUBLE_EQ(d.fraction_differing, 200.0 / 5000.0);
  EXPECT_EQ(d.max_abs, 100);
  EXPECT_DOUBLE_EQ(d.mean_abs, (200.0 * 100 + 2) / 5000.0);
  EXPECT_DOUBLE_EQ(compare_images(a, b).fraction_differing, 201.0 / 5000.0);  // tolerance 0 counts the pixel

  const RgbImage out = read_png(dir / "diff.png");
  const Rgb8 lit = yellow_scale(100, 200);  // half of full scale: a clear mid yellow
  EXPECT_EQ(lit, (Rgb8{159, 159, 0}));
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const bool in_block = x >= 40 && x < 60 && y >= 20 && y < 30;
      ASSERT_EQ(out.at(x, y), (in_block ? lit : Rgb8{0, 0, 0})) << x << "," << y;
    }
  EXPECT_TRUE(yellowish(lit));
}

TEST(ImageDifference, FullScaleZeroMeansTheLargestDifferenceIsWhite) {
  RgbImage a(10, 10, {10, 10, 10}), b = a;
  b.set(3, 3, {60, 10, 10});  // 50
  b.set(6, 6, {35, 10, 10});  // 25
  const RgbImage out = difference_image(a, b);
  EXPECT_EQ(out.at(3, 3), (Rgb8{255, 255, 255}));
  EXPECT_TRUE(yellowish(out.at(6, 6)));
  EXPECT_EQ(out.at(0, 0), (Rgb8{0, 0, 0}));
}

TEST(ImageDifference, YellowScaleRisesMonotonically) {
  Rgb8 previous{0, 0, 0};
  for (int d = 0; d <= 255; ++d) {
    const Rgb8 c = yellow_scale(d, 255);
    EXPECT_EQ(c.r, c.g);
    EXPECT_GE(c.r, previous.r);
    EXPECT_GE(c.b, previous.b);
    previous = c;
  }
  EXPECT_EQ(yellow_scale(255, 255), (Rgb8{255, 255, 255}));
  EXPECT_EQ(yellow_scale(0, 255), (Rgb8{0, 0, 0}));
}

TEST(ImageDifference, SizeMismatchNamesBothSizes) {
  try {
    compare_images(RgbImage(100, 50, {}), RgbImage(64, 48, {}));
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("100x50"));
    EXPECT_THAT(e.what(), HasSubstr("64x48"));
  }
  ivorybill::testing::ScratchDir dir;
  write_png(RgbImage(100, 50, {}), dir / "a.png");
  write_png(RgbImage(64, 48, {}), dir / "b.png");
  try {
    write_difference_png(dir / "a.png", dir / "b.png", dir / "diff.png");
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("a.png is 100x50"));
    EXPECT_THAT(e.what(), HasSubstr("b.png is 64x48"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "diff.png"));
  EXPECT_THROW(compare_images(RgbImage(4, 4, {}), RgbImage(4, 4, {}), 300), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::qa
