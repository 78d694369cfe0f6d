#include "qa/run_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
