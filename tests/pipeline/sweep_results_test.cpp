#include "pipeline/sweep_results.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "io/mesh_writer.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::ivorybill::testing::write_text;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Not;

// RFC 4180 reader for the assertions: quoted fields may hold commas, doubled quotes and line breaks.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, in_quotes = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"')
        field += '"', ++i;
      else if (c == '"')
        in_quotes = false;
      else
        field += c;
    } else if (c == '"' && field.empty() && !quoted) {
      in_quotes = quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field), field.clear(), quoted = false;
    } else if (c == '\n') {
      rows.back().push_back(field), field.clear(), quoted = false;
      rows.emplace_back();
    } else {
      field += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

TEST(SweepResultsCsv, FieldsAreQuotedPerRfc4180) {
  EXPECT_EQ(csv_field("plain text"), "plain text");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csv_field(""), "");
}

TEST(SweepResultsMetrics, NumericLeavesAreFlattenedArraysAndBooleansSkipped) {
  nlohmann::json j = {{"surface_metrics", {{"skin", {{"area_mm2", 12.5}, {"closed", true}, {"triangles", 40}}}}},
                      {"load", {{"format", "nrrd"}, {"geometry", {{"dims", {1, 2, 3}}}}}}};
  std::map<std::string, double> m;
  flatten_numeric_metrics(j, "", m);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_DOUBLE_EQ(m.at("surface_metrics.skin.area_mm2"), 12.5);
  EXPECT_DOUBLE_EQ(m.at("surface_metrics.skin.triangles"), 40);
}

// A 2 x 2 sweep (threshold x smoothing) whose run folders are written by hand: two complete runs, one
// that failed before its run directory (sweep_failure.json), one folder with no manifest.
class SweepResultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    write_text(dir_ / "ct.nrrd", "");
    write_text(dir_ / "base.yaml",
               "pipeline: base\ninput: ct.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n  thresholds: {}\n"
               "  skin_mask: {}\n  skin_surface: {}\n");
    write_text(dir_ / "sweep.yaml",
               "sweep: demo\ndescription: 'two <thresholds>'\npipeline: base.yaml\n"
               "grid:\n  thresholds.air_tissue_hu: [-500, -400]\n  skin_surface.smoothing_iterations: [0, 10]\n");
    sweep_ = load_sweep(dir_ / "sweep.yaml");
    out_ = dir_.path() / "out";
  }
  void complete_run(const std::string& id, double area, double p95, bool picture) {
    const auto run = out_ / "runs" / id;
    nlohmann::json manifest = {
        {"status", "complete"},
        {"config_hash", "x"},
        {"wall_seconds", 3.5},
        {"memory", {{"peak_rss_bytes", 123456789}}},
        {"stages", {{{"name", "load"}, {"seconds", 0.25}}, {{"name", "skin_surface"}, {"seconds", 1.5}}}}};
    write_text(run / "manifest.json", manifest.dump());
    nlohmann::json metrics = {{"surface_metrics",
                               {{"skin", {{"area_mm2", area}, {"closed", true}, {"triangles", 1000}}},
                                {"truth", {{"skin", {{"distance", {{"p95_mm", p95}}}}}}}}},
                              {"thresholds", {{"air_tissue_hu", -500.0}}},
                              {"skin_surface", {{"isosurface", {{"seconds", area / 1000}}}}},
                              {"skin_mask", {{"islands", {{"kept_components", {{{"volume_mm3", 5}}}}}}}}};
    write_text(run / "metrics.json", metrics.dump());
    if (picture) write_text(run / "report/view_dorsal.png", "png");
    write_text(run / "report/index.html", "<html></html>");
  }
  std::vector<std::vector<std::string>> csv() const { return parse_csv(read_file(out_ / "results.csv")); }

  ivorybill::testing::ScratchDir dir_;
  SweepConfig sweep_;
  std::filesystem::path out_;
};

TEST_F(SweepResultsTest, RowsFollowTheRunFoldersStatusRules) {
  complete_run("run-0000", 1000.0, 0.25, true);
  complete_run("run-0001", 1100.0, 0.35, false);
  write_text(out_ / "runs/run-0002/sweep_failure.json",
             nlohmann::json({{"error", "disk full, \"no space\"\nleft"}}).dump());
  // a run killed mid-way: metrics written, no manifest -> pending, and its numbers are not reported
  write_text(out_ / "runs/run-0003/metrics.json", R"({"surface_metrics": {"skin": {"area_mm2": 5}}})");

  SweepResultsSummary s = write_sweep_results(sweep_, out_);
  EXPECT_EQ(s.complete, 2u);
  EXPECT_EQ(s.failed, 1u);
  EXPECT_EQ(s.pending, 1u);
  EXPECT_EQ(s.running, 0u);

  auto rows = csv();
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_THAT(rows[0],
              ElementsAre("run_id", "status", "error", "input", "thresholds.air_tissue_hu",
                          "skin_surface.smoothing_iterations", "wall_seconds", "peak_rss_bytes", "seconds.load",
                          "seconds.skin_surface", "skin_surface.isosurface.seconds", "surface_metrics.skin.area_mm2",
                          "surface_metrics.skin.triangles", "surface_metrics.truth.skin.distance.p95_mm",
                          // a metric named like a swept parameter keeps its own, prefixed column
                          "metrics.thresholds.air_tissue_hu"));
  EXPECT_EQ(s.columns, rows[0]);
  auto cell = [&](std::size_t r, const std::string& column) {
    auto it = std::find(rows[0].begin(), rows[0].end(), column);
    return rows[r].at(static_cast<std::size_t>(it - rows[0].begin()));
  };
  for (std::size_t r = 1; r < rows.size(); ++r) EXPECT_EQ(rows[r].size(), rows[0].size()) << "row " << r;
  EXPECT_EQ(cell(1, "run_id"), "run-0000");
  EXPECT_EQ(cell(1, "status"), "complete");
  EXPECT_EQ(cell(1, "input"), (dir_.path() / "ct.nrrd").lexically_normal().string());
  EXPECT_EQ(cell(1, "thresholds.air_tissue_hu"), "-500");
  EXPECT_EQ(cell(2, "skin_surface.smoothing_iterations"), "10");
  EXPECT_EQ(cell(4, "thresholds.air_tissue_hu"), "-400");
  EXPECT_EQ(cell(1, "wall_seconds"), "3.5");
  EXPECT_EQ(cell(1, "peak_rss_bytes"), "123456789");
  EXPECT_EQ(cell(1, "seconds.skin_surface"), "1.5");
  EXPECT_EQ(cell(2, "surface_metrics.skin.area_mm2"), "1100");
  EXPECT_EQ(cell(1, "surface_metrics.truth.skin.distance.p95_mm"), "0.25");
  EXPECT_EQ(cell(1, "metrics.thresholds.air_tissue_hu"), "-500");
  EXPECT_EQ(cell(3, "status"), "failed");
  EXPECT_EQ(cell(3, "error"), "disk full, \"no space\"\nleft");  // survived quoting
  EXPECT_EQ(cell(3, "surface_metrics.skin.area_mm2"), "");
  EXPECT_EQ(cell(4, "status"), "pending");
  EXPECT_EQ(cell(4, "surface_metrics.skin.area_mm2"), "");
  EXPECT_EQ(cell(4, "wall_seconds"), "");
}

TEST_F(SweepResultsTest, ManifestStatusAndErrorWinAndRunningComesFromTheCaller) {
  complete_run("run-0000", 1000.0, 0.25, true);
  write_text(out_ / "runs/run-0001/manifest.json", R"({"status": "failed", "error": "skin_surface: empty mesh"})");
  write_text(out_ / "runs/run-0001/sweep_failure.json", R"({"error": "older attempt"})");
  write_text(out_ / "runs/run-0002/manifest.json", R"({"status": "cancelled", "error": "stopped"})");
  SweepResultsSummary s = write_sweep_results(sweep_, out_, {3});
  EXPECT_EQ(s.complete, 1u);
  EXPECT_EQ(s.failed, 1u);
  EXPECT_EQ(s.cancelled, 1u);
  EXPECT_EQ(s.running, 1u);
  EXPECT_EQ(s.pending, 0u);
  auto rows = csv();
  EXPECT_EQ(rows[2][1], "failed");
  EXPECT_EQ(rows[2][2], "skin_surface: empty mesh");
  EXPECT_EQ(rows[3][1], "cancelled");
  EXPECT_EQ(rows[4][1], "running");
  EXPECT_EQ(read_sweep_run(out_ / "runs/run-0000", true).status, "running");
}

TEST_F(SweepResultsTest, PlotsEachVaryingMetricAgainstEachNumericParameter) {
  complete_run("run-0000", 1000.0, 0.25, true);
  complete_run("run-0001", 1100.0, 0.35, false);
  complete_run("run-0002", 1300.0, 0.45, false);
  // a plot from an earlier rebuild that is not drawn again
  write_text(out_ / "report/plots/old_metric_vs_x.png", "stale");

  SweepResultsSummary s = write_sweep_results(sweep_, out_);
  // varying: area and p95 (triangles is constant, timings and the echoed threshold are left out); p95 first
  EXPECT_THAT(s.plotted_metrics,
              ElementsAre("surface_metrics.truth.skin.distance.p95_mm", "surface_metrics.skin.area_mm2"));
  ASSERT_EQ(s.plots.size(), 4u);
  for (const auto& png : s.plots) {
    EXPECT_TRUE(std::filesystem::is_regular_file(png)) << png;
    EXPECT_GT(std::filesystem::file_size(png), 1000u) << png;
    EXPECT_TRUE(std::filesystem::is_regular_file(std::filesystem::path(png).replace_extension(".svg"))) << png;
  }
  EXPECT_FALSE(std::filesystem::exists(out_ / "report/plots/old_metric_vs_x.png"));

  auto count = [](const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
  };
  // against the threshold: one line per smoothing value; runs 0 and 2 share smoothing 0 -> a line of 2 points
  const std::string by_threshold =
      read_file(out_ / "report/plots/surface_metrics.skin.area_mm2_vs_thresholds.air_tissue_hu.svg");
  EXPECT_EQ(count(by_threshold, "class='marker'"), 3u);
  EXPECT_EQ(count(by_threshold, "class='series'"), 1u);
  EXPECT_THAT(by_threshold, HasSubstr("skin_surface.smoothing_iterations=0"));
  EXPECT_THAT(by_threshold, HasSubstr("skin_surface.smoothing_iterations=10"));
  // against smoothing: one line per threshold; -500 has runs 0 and 1
  const std::string by_smoothing =
      read_file(out_ / "report/plots/surface_metrics.skin.area_mm2_vs_skin_surface.smoothing_iterations.svg");
  EXPECT_EQ(count(by_smoothing, "class='marker'"), 3u);
  EXPECT_THAT(by_smoothing, HasSubstr("thresholds.air_tissue_hu=-500"));

  const std::string html = read_file(out_ / "report/index.html");
  EXPECT_THAT(html, HasSubstr("<h1>ivorybill sweep - demo</h1>"));
  EXPECT_THAT(html, HasSubstr("two &lt;thresholds&gt;"));
  EXPECT_THAT(html, HasSubstr("<tr><th>complete</th><td>3</td></tr>"));
  EXPECT_THAT(html, HasSubstr("<tr><th>pending</th><td>1</td></tr>"));
  EXPECT_THAT(html, HasSubstr("<a href='../runs/run-0000/report/index.html'>run-0000</a>"));
  EXPECT_THAT(html, HasSubstr("<img src='../runs/run-0000/report/view_dorsal.png'"));
  EXPECT_THAT(html, HasSubstr("missing: no skin.vtp or skeleton.vtp in the run"));
  EXPECT_THAT(html, HasSubstr("missing: run pending"));
  EXPECT_THAT(html, HasSubstr("<img src='plots/surface_metrics.skin.area_mm2_vs_thresholds.air_tissue_hu.png'"));
  EXPECT_THAT(html,
              HasSubstr("run-0001 (complete): thresholds.air_tissue_hu=-500, skin_surface.smoothing_iterations=10"));
}

TEST_F(SweepResultsTest, ChosenMetricsArePlottedAndUnknownOnesNoted) {
  complete_run("run-0000", 1000.0, 0.25, false);
  complete_run("run-0003", 1200.0, 0.25, false);
  sweep_.result_metrics = {"surface_metrics.skin.triangles", "surface_metrics.nothing"};
  SweepResultsSummary s = write_sweep_results(sweep_, out_);
  EXPECT_THAT(s.plotted_metrics, ElementsAre("surface_metrics.skin.triangles", "surface_metrics.nothing"));
  EXPECT_EQ(s.plots.size(), 2u);  // triangles against both parameters, even though constant
  ASSERT_FALSE(s.notes.empty());
  EXPECT_THAT(s.notes[0], HasSubstr("surface_metrics.nothing"));
  EXPECT_THAT(read_file(out_ / "report/index.html"), HasSubstr("surface_metrics.nothing"));
}

TEST_F(SweepResultsTest, NoCompleteRunStillWritesTheTableAndReport) {
  SweepResultsSummary s = write_sweep_results(sweep_, out_);
  EXPECT_EQ(s.pending, 4u);
  EXPECT_TRUE(s.plots.empty());
  auto rows = csv();
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_THAT(rows[0], ElementsAre("run_id", "status", "error", "input", "thresholds.air_tissue_hu",
                                   "skin_surface.smoothing_iterations", "wall_seconds", "peak_rss_bytes"));
  EXPECT_THAT(read_file(out_ / "report/index.html"), HasSubstr("No plots"));
}

TEST_F(SweepResultsTest, QuotedTextParametersAreShownWithoutQuotes) {
  write_text(dir_ / "sweep2.yaml",
             "sweep: methods\npipeline: base.yaml\ngrid:\n  skin_surface.method: [\"flying_edges\", openvdb]\n");
  const SweepConfig s = load_sweep(dir_ / "sweep2.yaml");
  ASSERT_EQ(s.runs.size(), 2u);
  EXPECT_EQ(s.runs[0].parameters[0].second, "\"flying_edges\"");  // as given, so --set reads it the same way
  write_sweep_results(s, out_);
  auto rows = csv();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1][4], "flying_edges");
  EXPECT_EQ(rows[2][4], "openvdb");
}

TEST_F(SweepResultsTest, ARunWithoutViewsGetsAThumbnailFromItsSurfaces) {
  complete_run("run-0000", 1000.0, 0.25, false);
  // A closed tetrahedron as the run's skin.
  TriMesh tet;
  tet.vertices = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  io::write_mesh(out_ / "runs/run-0000/skin.vtp", tet, io::MeshFormat::vtp);
  write_sweep_results(sweep_, out_);
  const auto png = out_ / "report/thumbnails/run-0000.png";
  ASSERT_TRUE(std::filesystem::is_regular_file(png));
  EXPECT_GT(std::filesystem::file_size(png), 500u);
  EXPECT_THAT(read_file(out_ / "report/index.html"), HasSubstr("<img src='thumbnails/run-0000.png'"));
}

}  // namespace
}  // namespace ivorybill::pipeline
