#include "qa/chart.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "qa/png_image.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::qa {
namespace {

std::vector<ChartRect> rects_with_role(const ChartScene& s, const std::string& role) {
  std::vector<ChartRect> out;
  for (const auto& shape : s.shapes)
    if (const auto* r = std::get_if<ChartRect>(&shape); r && r->role == role) out.push_back(*r);
  return out;
}

std::vector<ChartText> texts_with_role(const ChartScene& s, const std::string& role) {
  std::vector<ChartText> out;
  for (const auto& shape : s.shapes)
    if (const auto* t = std::get_if<ChartText>(&shape); t && t->role == role) out.push_back(*t);
  return out;
}

bool is_nice(double step) {
  const double e = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double f = step / e;
  return std::abs(f - 1) < 1e-9 || std::abs(f - 2) < 1e-9 || std::abs(f - 5) < 1e-9 || std::abs(f - 10) < 1e-9;
}

TEST(ChartTicks, NiceNumbersCoveringTheRange) {
  struct Case {
    double lo, hi;
  };
  for (const Case c : {Case{0, 2.35}, Case{0, 272.9}, Case{-3.2, 7.9}, Case{0.011, 0.158}, Case{1e5, 1.7e6},
                       Case{12, 12}, Case{0, 0}}) {
    const std::vector<double> t = nice_ticks(c.lo, c.hi, 5);
    ASSERT_GE(t.size(), 2u) << c.lo << ".." << c.hi;
    EXPECT_LE(t.front(), c.lo) << c.lo << ".." << c.hi;
    EXPECT_GE(t.back(), c.hi) << c.lo << ".." << c.hi;
    EXPECT_LE(t.size(), 9u) << c.lo << ".." << c.hi;
    const double step = t[1] - t[0];
    EXPECT_TRUE(is_nice(step)) << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(t[i] / step, std::round(t[i] / step), 1e-9) << "tick " << t[i] << " is not a multiple of " << step;
      if (i > 0) {
        EXPECT_NEAR(t[i] - t[i - 1], step, step * 1e-9);
      }
    }
  }
  EXPECT_EQ(nice_ticks(0, 2.35, 5), (std::vector<double>{0, 0.5, 1, 1.5, 2, 2.5}));
  EXPECT_EQ(tick_text(0.5, 0.5), "0.5");
  EXPECT_EQ(tick_text(1500, 500), "1500");
  EXPECT_EQ(tick_text(-0.0, 0.2), "0.0");
}

TEST(ChartTicks, LogTicksAreDecadesCoveringTheRange) {
  const std::vector<double> t = log_ticks(3, 4.2e5);
  EXPECT_EQ(t.front(), 1);
  EXPECT_EQ(t.back(), 1e6);
  EXPECT_EQ(t.size(), 7u);
  const std::vector<double> fine = log_ticks(0.2, 7);
  EXPECT_EQ(fine, (std::vector<double>{0.1, 0.2, 0.5, 1, 2, 5, 10}));
  EXPECT_THROW(log_ticks(0, 10), InvalidInputError);
  EXPECT_THROW(nice_ticks(std::nan(""), 1), InvalidInputError);
}

BarChart stage_chart() {
  BarChart c;
  c.title = "Stages";
  c.labels = {"load", "masks", "qa_images"};
  c.measures = {BarMeasure{.axis_title = "time (s)", .value_unit = " s", .series = {{"run", {0.5, 1.0, 2.35}}}},
                BarMeasure{.axis_title = "peak RSS (MB)", .value_unit = " MB", .series = {{"run", {100, 120, 273}}}}};
  return c;
}

TEST(BarChart, BarLengthIsProportionalToValue) {
  const ChartScene s = bar_chart_scene(stage_chart());
  const auto bars = rects_with_role(s, "bar");
  ASSERT_EQ(bars.size(), 6u);
  // Per measure: length / value is the same for every bar (to within a pixel).
  for (int m = 0; m < 2; ++m) {
    const double values[2][3] = {{0.5, 1.0, 2.35}, {100, 120, 273}};
    const double px_per_unit = (bars[m * 3 + 2].x1 - bars[m * 3 + 2].x0) / values[m][2];
    EXPECT_GT(px_per_unit * values[m][2], 100) << "longest bar is too short to judge";
    for (int r = 0; r < 3; ++r) {
      const auto& b = bars[m * 3 + r];
      EXPECT_NEAR(b.x1 - b.x0, px_per_unit * values[m][r], 1.0) << b.tag;
      EXPECT_NEAR(b.x0, bars[m * 3].x0, 1e-9) << "bars share their zero";
    }
  }
  // Measures side by side: the second panel starts right of the first one's longest bar.
  EXPECT_GT(bars[3].x0, bars[2].x1);
  // Ticks of the time axis: 0 .. 2.5 by 0.5.
  std::vector<std::string> ticks;
  for (const auto& t : texts_with_role(s, "tick")) ticks.push_back(t.text);
  EXPECT_THAT(ticks, ::testing::IsSupersetOf({"0.0", "0.5", "2.5", "0", "100", "300"}));
}

TEST(BarChart, SvgHasLabelsValuesAndAxisTitles) {
  const std::string svg = bar_chart_svg(stage_chart());
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr(">qa_images</text>"));
  EXPECT_THAT(svg, HasSubstr(">2.35 s</text>"));
  EXPECT_THAT(svg, HasSubstr(">273 MB</text>"));
  EXPECT_THAT(svg, HasSubstr(">time (s)</text>"));
  EXPECT_THAT(svg, HasSubstr(">peak RSS (MB)</text>"));
  EXPECT_THAT(svg, HasSubstr("class='bar'"));
  EXPECT_THAT(svg, HasSubstr("data-tag='qa_images / time (s) / run'"));
}

TEST(BarChart, PngHasBarColoursAtBarPositions) {
  ivorybill::testing::ScratchDir dir;
  BarChart c = stage_chart();
  c.measures[0].series.push_back({"B", {0.7, 0.2, 1.9}});  // two series: grouped bars and a legend
  write_bar_chart_png(c, dir / "bars.png");
  testing::keep_for_viewing(dir / "bars.png");
  const RgbImage im = read_png(dir / "bars.png");
  const ChartScene s = bar_chart_scene(c);
  EXPECT_EQ(im.width, s.width);
  EXPECT_EQ(im.height, s.height);
  int checked = 0;
  for (const auto& b : rects_with_role(s, "bar")) {
    const Rgb8 expected = b.tag.ends_with("/ B") ? palette_colour(1) : palette_colour(0);
    const int x = static_cast<int>((b.x0 + b.x1) / 2), y = static_cast<int>((b.y0 + b.y1) / 2);
    EXPECT_EQ(im.at(x, y), expected) << b.tag;
    // Just past the bar's end: not the bar colour.
    EXPECT_NE(im.at(static_cast<int>(std::lround(b.x1)) + 1, y), expected) << b.tag;
    ++checked;
  }
  EXPECT_EQ(checked, 9);
}

TEST(BarChart, MissingValueReferenceLinesAndNegativeValues) {
  BarChart c;
  c.labels = {"skin", "skeleton"};
  c.measures = {BarMeasure{.axis_title = "volume error (%)",
                           .series = {{"run", {-0.46, std::nullopt}}},
                           .references = {{-1, "limit -1"}}}};
  const ChartScene s = bar_chart_scene(c);
  const auto bars = rects_with_role(s, "bar");
  ASSERT_EQ(bars.size(), 1u);
  EXPECT_LT(bars[0].x1, bars[0].x0);  // extends left of zero
  const std::string svg = scene_svg(s);
  EXPECT_THAT(svg, HasSubstr(">n/a</text>"));
  EXPECT_THAT(svg, HasSubstr(">limit -1</text>"));
  EXPECT_THAT(svg, HasSubstr("stroke-dasharray"));
}

TEST(BarChart, BadInputIsInvalidInput) {
  BarChart nan_chart = stage_chart();
  nan_chart.measures[0].series[0].values[1] = std::numeric_limits<double>::quiet_NaN();
  try {
    bar_chart_scene(nan_chart);
    FAIL() << "NaN accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("masks"));
    EXPECT_THAT(e.what(), HasSubstr("finite"));
  }
  BarChart empty;
  empty.measures = {BarMeasure{.axis_title = "t", .series = {{"run", {}}}}};
  EXPECT_THROW(bar_chart_scene(empty), InvalidInputError);
  BarChart mismatch = stage_chart();
  mismatch.measures[1].series[0].values.pop_back();
  EXPECT_THROW(bar_chart_scene(mismatch), InvalidInputError);
  BarChartOptions narrow;
  narrow.width = 10;
  EXPECT_THROW(bar_chart_scene(stage_chart(), narrow), ConfigError);
}

XyChart sweep() {
  XyChart c;
  c.title = "p95 against smoothing";
  c.x_axis.title = "smoothing iterations";
  c.y_axis.title = "p95 distance (voxels)";
  c.series = {{.name = "flying_edges", .points = {{10, 0.31}, {20, 0.22}, {40, 0.25, "chosen"}}},
              {.name = "openvdb", .points = {{10, 0.40}, {20, 0.35}, {40, 0.30}}}};
  return c;
}

TEST(XyChart, PointsLandOnTheirTicks) {
  const ChartScene s = xy_chart_scene(sweep());
  std::vector<ChartMarker> markers;
  std::vector<ChartText> x_ticks, y_ticks;
  for (const auto& shape : s.shapes)
    if (const auto* m = std::get_if<ChartMarker>(&shape); m && m->role == "marker") markers.push_back(*m);
  for (const auto& t : texts_with_role(s, "tick"))
    (t.style.align == TextStyle::Align::center ? x_ticks : y_ticks).push_back(t);
  ASSERT_EQ(markers.size(), 6u);
  auto tick_x = [&](const std::string& text) {
    for (const auto& t : x_ticks)
      if (t.text == text) return t.x;
    ADD_FAILURE() << "no x tick " << text;
    return 0.0;
  };
  EXPECT_NEAR(markers[0].centre.x, tick_x("10"), 1e-6);
  EXPECT_NEAR(markers[1].centre.x, tick_x("20"), 1e-6);
  EXPECT_NEAR(markers[2].centre.x, tick_x("40"), 1e-6);
  // y: linear between ticks, larger values higher.
  EXPECT_LT(markers[3].centre.y, markers[5].centre.y);
  const double y0 = markers[1].centre.y, y1 = markers[4].centre.y;  // 0.22 and 0.35
  const double y_mid = markers[5].centre.y;                        // 0.30
  EXPECT_NEAR((y_mid - y0) / (y1 - y0), (0.30 - 0.22) / (0.35 - 0.22), 1e-9);
  // Series colours from the palette in order.
  EXPECT_EQ(markers[0].fill, palette_colour(0));
  EXPECT_EQ(markers[3].fill, palette_colour(1));
  const std::string svg = scene_svg(s);
  EXPECT_THAT(svg, HasSubstr(">flying_edges</text>"));
  EXPECT_THAT(svg, HasSubstr(">openvdb</text>"));
  EXPECT_THAT(svg, HasSubstr(">chosen</text>"));
  EXPECT_THAT(svg, HasSubstr(">smoothing iterations</text>"));
  EXPECT_THAT(svg, HasSubstr("rotate(-90)'>p95 distance (voxels)</text>"));
}

TEST(XyChart, LogAxisAndPngMarkers) {
  XyChart c;
  c.x_axis = {.title = "triangles", .log = true};
  c.y_axis = {.title = "seconds (s)"};
  c.series = {{.name = "", .points = {{1e3, 0.1}, {1e4, 0.9}, {1e5, 8.0}}, .colour_index = 3}};
  const ChartScene s = xy_chart_scene(c);
  std::vector<ChartMarker> markers;
  for (const auto& shape : s.shapes)
    if (const auto* m = std::get_if<ChartMarker>(&shape); m && m->role == "marker") markers.push_back(*m);
  ASSERT_EQ(markers.size(), 3u);
  // Decades equally spaced on a log axis.
  EXPECT_NEAR(markers[1].centre.x - markers[0].centre.x, markers[2].centre.x - markers[1].centre.x, 1e-6);
  ivorybill::testing::ScratchDir dir;
  write_xy_chart_png(c, dir / "xy.png");
  testing::keep_for_viewing(dir / "xy.png");
  const RgbImage im = read_png(dir / "xy.png");
  for (const auto& m : markers)
    EXPECT_EQ(im.at(static_cast<int>(m.centre.x), static_cast<int>(m.centre.y)), palette_colour(3));
}

TEST(XyChart, BadInputIsInvalidInput) {
  XyChart none;
  EXPECT_THROW(xy_chart_scene(none), InvalidInputError);
  XyChart empty = sweep();
  empty.series[1].points.clear();
  try {
    xy_chart_scene(empty);
    FAIL() << "empty series accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'openvdb' has no points"));
  }
  XyChart nan = sweep();
  nan.series[0].points[1].y = std::numeric_limits<double>::infinity();
  EXPECT_THROW(xy_chart_scene(nan), InvalidInputError);
  XyChart negative_log = sweep();
  negative_log.y_axis.log = true;
  negative_log.series[0].points[0].y = -0.5;
  try {
    xy_chart_scene(negative_log);
    FAIL() << "negative value on a log axis accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("y = -0.5"));
    EXPECT_THAT(e.what(), HasSubstr("log y axis"));
  }
}

}  // namespace
}  // namespace ivorybill::qa
