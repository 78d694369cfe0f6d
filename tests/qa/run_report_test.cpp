#include "qa/run_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "qa/headless_display.h"
#include "qa/mesh_render.h"
#include "qa/report_panel.h"
#include "support/test_support.h"

using ::testing::HasSubstr;
using ::testing::Not;

namespace ivorybill::qa {
namespace {

nlohmann::json manifest() {
  return {{"pipeline", {{"name", "tucked"}}},
          {"input", {{"path", "scan.nrrd"}}},
          {"versions", {{"ivorybill", "0.1.0"}}},
          {"stages",
           nlohmann::json::array({{{"name", "load"}, {"seconds", 1.5}, {"peak_rss_bytes", 1e8}, {"hash", "abcdef"}}})}};
}

TEST(RunReport, ImagesCaptionsMissingPanelsMetricsAndConfig) {
  nlohmann::json m = manifest(), metrics = {{"skin", {{"area_mm2", 1234.5}}}};
  RunReportInput in;
  in.manifest = &m;
  in.metrics = &metrics;
  in.resolved_yaml = "pipeline: tucked\n";
  in.histogram = HistogramSeries{-1000, 10, {5, 50, 500}};
  in.histogram_marks.window = HuWindow{400, 2000};
  in.images = {{"skin_dorsal.png", "Skin over skeleton, dorsal", "", false},
               {"", "Skin over skeleton, left lateral", "skin mesh is empty", false}};
  std::string html = render_run_report(in);
  EXPECT_THAT(html, HasSubstr("<img src='skin_dorsal.png' alt='Skin over skeleton, dorsal'>"));
  EXPECT_THAT(html, HasSubstr("<figcaption>Skin over skeleton, dorsal</figcaption>"));
  EXPECT_THAT(html, HasSubstr("missing: skin mesh is empty"));
  EXPECT_THAT(html, HasSubstr("<figcaption>Skin over skeleton, left lateral</figcaption>"));
  EXPECT_THAT(html, HasSubstr("skin.area_mm2"));
  EXPECT_THAT(html, HasSubstr("pipeline: tucked"));
  EXPECT_THAT(html, HasSubstr("window L 400 W 2000"));
  EXPECT_THAT(html, Not(HasSubstr("Report incomplete")));  // an empty mesh is a result, not a missing part
}

TEST(RunReport, NoDisplayMarksTheReportIncomplete) {
  nlohmann::json m = manifest();
  RunReportInput in;
  in.manifest = &m;
  in.images = {{"", "dorsal", "no X display for rendering: install xvfb", true}};
  std::string html = render_run_report(in);
  EXPECT_THAT(html, HasSubstr("Report incomplete"));
  EXPECT_THAT(html, HasSubstr("<li>no X display for rendering: install xvfb</li>"));
}

TEST(RunReport, FileNamesAndCaptionsAreEscaped) {
  nlohmann::json m = manifest();
  RunReportInput in;
  in.manifest = &m;
  in.images = {{"a'b.png", "<b>x</b>", "", false}};
  std::string html = render_run_report(in);
  EXPECT_THAT(html, HasSubstr("src='a&#39;b.png'"));
  EXPECT_THAT(html, HasSubstr("&lt;b&gt;x&lt;/b&gt;"));
}

TEST(ReportPanel, KnownFailuresBecomeMissingPanels) {
  ivorybill::testing::ScratchDir dir;
  ReportImage ok = make_report_panel(dir.path(), "a.png", "A", [](const std::filesystem::path&) {});
  EXPECT_EQ(ok.file, "a.png");
  EXPECT_TRUE(ok.missing.empty());
  ReportImage no_display = make_report_panel(dir.path(), "b.png", "B", [](const std::filesystem::path&) {
    throw DisplayUnavailableError("no X display: install xvfb");
  });
  EXPECT_TRUE(no_display.file.empty());
  EXPECT_TRUE(no_display.incomplete);
  EXPECT_THAT(no_display.missing, HasSubstr("install xvfb"));
  ReportImage empty = make_report_panel(dir.path(), "c.png", "C", [](const std::filesystem::path&) {
    throw NothingToRenderError("every mesh is empty");
  });
  EXPECT_FALSE(empty.incomplete);
  EXPECT_THAT(empty.missing, HasSubstr("empty"));
  EXPECT_THROW(
      make_report_panel(dir.path(), "d.png", "D", [](const std::filesystem::path&) { throw IOError("disk full"); }),
      IOError);
}

}  // namespace
}  // namespace ivorybill::qa

namespace ivorybill::qa {
namespace {

nlohmann::json two_stage_manifest() {
  return {{"pipeline", {{"name", "tucked"}}},
          {"input", {{"path", "scan.nrrd"}}},
          {"versions", {{"ivorybill", "0.1.0"}}},
          {"stages", nlohmann::json::array({{{"name", "load"}, {"seconds", 1.5}, {"peak_rss_bytes", 1e8}, {"hash", "ab"}},
                                            {{"name", "qa_images"}, {"seconds", 3.0}, {"peak_rss_bytes", 2.5e8}, {"hash", "cd"}},
                                            {{"name", "broken"}, {"seconds", 0.2}, {"status", "failed"}}})}};
}

nlohmann::json surface_metrics_with_truth() {
  return {{"surface_metrics",
           {{"skin", {{"triangles", 40000}, {"vertices", 20000}}},
            {"skeleton", {{"triangles", 12000}, {"vertices", 6100}}},
            {"truth",
             {{"skin", {{"distance", {{"mean_voxels", 0.07}, {"p95_voxels", 0.22}}}, {"volume_error_percent", -0.46}}},
              {"skeleton", {{"distance", {{"mean_voxels", 0.11}, {"p95_voxels", 0.36}}}, {"volume_error_percent", -34.8}}}}}}}};
}

TEST(RunReportCharts, StagesChartInlineWithSecondsAndPeakRss) {
  nlohmann::json m = two_stage_manifest();
  RunReportInput in;
  in.manifest = &m;
  in.chart_files = true;
  const std::string html = render_run_report(in);
  EXPECT_THAT(html, HasSubstr("<figure class='chart' id='chart-stages'>"));
  EXPECT_THAT(html, HasSubstr(">time (s)</text>"));
  EXPECT_THAT(html, HasSubstr(">peak RSS so far (MB)</text>"));
  EXPECT_THAT(html, HasSubstr(">3 s</text>"));
  EXPECT_THAT(html, HasSubstr(">250 MB</text>"));
  EXPECT_THAT(html, HasSubstr("<a href='stages.png'>"));
  EXPECT_THAT(html, HasSubstr("<a href='stages.svg'>"));
  // The failed stage has a time but no memory record: its RSS bar is missing, not zero.
  const auto charts = report_charts(m, nullptr);
  ASSERT_EQ(charts.size(), 1u);
  EXPECT_EQ(charts[0].chart.labels, (std::vector<std::string>{"load", "qa_images", "broken"}));
  EXPECT_FALSE(charts[0].chart.measures[1].series[0].values[2].has_value());
  // Without chart files (a page rendered on its own) there are no links to them.
  in.chart_files = false;
  EXPECT_THAT(render_run_report(in), Not(HasSubstr("stages.png")));
}

TEST(RunReportCharts, SurfaceChartsOnlyWithTheirMetrics) {
  nlohmann::json m = two_stage_manifest();
  nlohmann::json metrics = surface_metrics_with_truth();
  std::vector<std::string> stems;
  for (const auto& c : report_charts(m, &metrics)) stems.push_back(c.stem);
  EXPECT_EQ(stems, (std::vector<std::string>{"stages", "surface_sizes", "surface_distances", "surface_volume_errors"}));
  metrics["surface_metrics"].erase("truth");
  stems.clear();
  for (const auto& c : report_charts(m, &metrics)) stems.push_back(c.stem);
  EXPECT_EQ(stems, (std::vector<std::string>{"stages", "surface_sizes"}));

  metrics = surface_metrics_with_truth();
  RunReportInput in;
  in.manifest = &m;
  in.metrics = &metrics;
  const std::string html = render_run_report(in);
  EXPECT_THAT(html, HasSubstr("id='chart-surface_distances'"));
  EXPECT_THAT(html, HasSubstr(">target 0.25</text>"));
  EXPECT_THAT(html, HasSubstr(">target 0.5</text>"));
  EXPECT_THAT(html, HasSubstr(">-34.80 %</text>"));
}

TEST(RunReportCharts, WrittenAsPngAndSvgWithTheBarsOfTheManifest) {
  ivorybill::testing::ScratchDir dir;
  nlohmann::json m = two_stage_manifest();
  const auto charts = report_charts(m, nullptr);
  const auto files = write_report_charts(charts, dir.path());
  EXPECT_EQ(files, (std::vector<std::string>{"stages.png", "stages.svg"}));
  const RgbImage im = read_png(dir / "stages.png");
  const ChartScene scene = bar_chart_scene(charts[0].chart);
  ASSERT_EQ(im.width, scene.width);
  int bars = 0;
  for (const auto& shape : scene.shapes)
    if (const auto* r = std::get_if<ChartRect>(&shape); r && r->role == "bar") {
      EXPECT_EQ(im.at(static_cast<int>((r->x0 + r->x1) / 2), static_cast<int>((r->y0 + r->y1) / 2)), palette_colour(0))
          << r->tag;
      ++bars;
    }
  EXPECT_EQ(bars, 5);  // 3 times + 2 memory records
  EXPECT_EQ(read_file(dir / "stages.svg"), scene_svg(scene));
}

}  // namespace
}  // namespace ivorybill::qa
