#include "pipeline/run_report_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/hash.h"
#include "qa/chart.h"
#include "qa/png_image.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::pipeline {
namespace {

// A finished run directory written by hand: manifest with two stages, metrics with surfaces and a truth.
void write_run(const std::filesystem::path& dir) {
  const nlohmann::json manifest = {
      {"pipeline", {{"name", "reconstruct"}}},
      {"input", {{"path", "ct.nrrd"}}},
      {"versions", {{"ivorybill", "0.1.0"}}},
      {"status", "complete"},
      {"stages",
       nlohmann::json::array({{{"name", "load"}, {"seconds", 0.5}, {"peak_rss_bytes", 1e8}, {"hash", "ab"}},
                              {{"name", "skin_surface"}, {"seconds", 2.0}, {"peak_rss_bytes", 2e8}, {"hash", "cd"}}})},
      {"outputs", nlohmann::json::array()}};
  const nlohmann::json metrics = {
      {"surface_metrics",
       {{"skin", {{"triangles", 40000}, {"vertices", 20000}}},
        {"truth",
         {{"skin", {{"distance", {{"mean_voxels", 0.07}, {"p95_voxels", 0.22}}}, {"volume_error_percent", -0.5}}}}}}}};
  std::filesystem::create_directories(dir);
  write_file_atomic(dir / "manifest.json", manifest.dump(2));
  write_file_atomic(dir / "metrics.json", metrics.dump(2));
}

TEST(RunReportFiles, RebuildWritesTheChartsAndRecordsThem) {
  ivorybill::testing::ScratchDir scratch;
  const auto dir = scratch / "run";
  write_run(dir);
  rebuild_report(dir);
  const std::string page = read_file(dir / "report/index.html");
  EXPECT_THAT(page, HasSubstr("id='chart-stages'"));
  EXPECT_THAT(page, HasSubstr("<a href='stages.png'>"));
  EXPECT_THAT(page, HasSubstr("id='chart-surface_distances'"));
  const nlohmann::json m = nlohmann::json::parse(read_file(dir / "manifest.json"));
  std::vector<std::string> recorded;
  for (const auto& o : m["outputs"]) {
    recorded.push_back(o["path"]);
    EXPECT_EQ(o["sha256"], sha256_file(dir / o["path"].get<std::string>())) << o["path"];
  }
  EXPECT_THAT(recorded, ::testing::UnorderedElementsAre(
                            "report/index.html", "report/stages.png", "report/stages.svg", "report/surface_sizes.png",
                            "report/surface_sizes.svg", "report/surface_distances.png", "report/surface_distances.svg",
                            "report/surface_volume_errors.png", "report/surface_volume_errors.svg"));
  // The PNG is the chart of this manifest: 760 px wide, bars in the first palette colour.
  const qa::RgbImage im = qa::read_png(dir / "report/stages.png");
  EXPECT_EQ(im.width, 760);
  std::size_t blue = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) blue += im.at(x, y) == qa::palette_colour(0);
  EXPECT_GT(blue, 1000u);
  // Rebuilding again gives the same files (the report is a function of the run directory).
  const std::string png_hash = sha256_file(dir / "report/stages.png");
  rebuild_report(dir);
  EXPECT_EQ(sha256_file(dir / "report/stages.png"), png_hash);
  EXPECT_EQ(nlohmann::json::parse(read_file(dir / "manifest.json"))["outputs"].size(), recorded.size());
}

TEST(RunReportFiles, RenderReportsTheChartFilesItWrote) {
  ivorybill::testing::ScratchDir scratch;
  const auto dir = scratch / "run";
  write_run(dir);
  const nlohmann::json manifest = nlohmann::json::parse(read_file(dir / "manifest.json"));
  std::vector<std::string> written;
  const std::string page = render_report_from_run_dir(dir, manifest, &written);
  EXPECT_THAT(written, ::testing::Contains("report/stages.png"));
  for (const auto& f : written) EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  EXPECT_THAT(page, HasSubstr("surface_sizes.svg"));
}

}  // namespace
}  // namespace ivorybill::pipeline
