#include "qa/histogram_plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "qa/png_image.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;
using ::testing::Not;

namespace ivorybill::qa {
namespace {

using namespace ivorybill::qa::testing;

// Air peak at -1000, soft tissue at 40, bone at 1200 HU; 10 HU bins over [-1100, 2000).
HistogramSeries bird_like() {
  HistogramSeries h{-1100, 10, std::vector<std::int64_t>(310, 0)};
  auto peak = [&](double hu, double sigma, double n) {
    for (std::size_t b = 0; b < h.counts.size(); ++b) {
      double x = h.first_hu + (b + 0.5) * h.bin_width_hu;
      h.counts[b] += static_cast<std::int64_t>(n * std::exp(-0.5 * (x - hu) * (x - hu) / (sigma * sigma)));
    }
  };
  peak(-1000, 20, 1e6);
  peak(40, 40, 1e5);
  peak(1200, 150, 1e4);
  return h;
}

HistogramMarks marks() {
  HistogramMarks m;
  m.window = HuWindow{400, 2000};
  m.thresholds = {{-400, "skin", {0.85, 0.25, 0.45}}, {300, "bone", {0.1, 0.55, 0.8}}};
  return m;
}

TEST(HistogramPlot, PngShowsWindowAndThresholds) {
  ivorybill::testing::ScratchDir dir;
  HistogramPlotOptions o;
  o.title = "HU histogram";
  write_histogram_png(bird_like(), marks(), dir / "histogram.png", o);
  keep_for_viewing(dir / "histogram.png");
  RgbImage im = read_png(dir / "histogram.png");
  ASSERT_EQ(im.width, o.width);
  ASSERT_EQ(im.height, o.height);
  // Threshold lines: full-height columns in their exact colours.
  for (const auto& t : marks().thresholds) {
    std::size_t n = 0;
    const Rgb8 c = to_rgb8(t.rgb);
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) n += im.at(x, y) == c;
    EXPECT_GT(n, static_cast<std::size_t>(2 * (o.height - 100))) << t.label;
  }
  // The window band tints the plot background yellow: plot background is (250,250,250) outside it.
  std::size_t yellow = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      Rgb8 c = im.at(x, y);
      yellow += c.r > 230 && c.g > 215 && c.b < 210;
    }
  EXPECT_GT(yellow, 10000u);
}

TEST(HistogramPlot, SvgMarksWindowAndThresholds) {
  std::string svg = histogram_svg(bird_like(), marks());
  EXPECT_THAT(svg, HasSubstr("window L 400 W 2000"));
  EXPECT_THAT(svg, HasSubstr("skin -400 HU"));
  EXPECT_THAT(svg, HasSubstr("bone 300 HU"));
  EXPECT_THAT(svg, HasSubstr("class='threshold'"));
  std::string plain = histogram_svg(bird_like());
  EXPECT_THAT(plain, HasSubstr("<svg"));
  EXPECT_THAT(plain, HasSubstr("soft tissue (60)"));
  EXPECT_THAT(plain, Not(HasSubstr("window L")));
}

TEST(HistogramPlot, EmptySeriesIsInvalidInput) {
  ivorybill::testing::ScratchDir dir;
  EXPECT_THROW(write_histogram_png(HistogramSeries{}, {}, dir / "h.png"), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::qa
