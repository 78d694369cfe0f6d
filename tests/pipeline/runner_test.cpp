#include "pipeline/runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "io/nrrd_writer.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;

class RunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Volume v;
    v.geometry.dims = {8, 6, 4};
    v.geometry.spacing = {0.5, 0.5, 1.0};
    v.voxels.resize(8 * 6 * 4);
    for (std::size_t n = 0; n < v.voxels.size(); ++n) v.voxels[n] = n % 4 == 0 ? 1000 : -1000;  // 25% bone
    io::write_nrrd(dir_ / "scan.nrrd", v);
    ivorybill::testing::write_text(
        dir_ / "p.yaml",
        "pipeline: test\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics: {bin_width_hu: 50}\n");
  }
  PipelineConfig config(const std::vector<std::string>& sets = {}) {
    ConfigOverrides o;
    o.sets = sets;
    return load_pipeline(dir_ / "p.yaml", o);
  }
  RunOptions options(bool force = false) {
    RunOptions o;
    o.out = dir_ / "run";
    o.force = force;
    o.command_line = "test";
    return o;
  }
  ivorybill::testing::ScratchDir dir_;
};

TEST_F(RunnerTest, PlanReadsTheHeaderAndEstimatesMemory) {
  PipelineConfig c = config();
  RunPlan plan = plan_pipeline(c);
  ASSERT_TRUE(plan.header.has_value());
  EXPECT_EQ(plan.header->geometry.dims[0], 8);
  ASSERT_EQ(plan.stages.size(), 2u);
  EXPECT_EQ(plan.stages[0].memory.kept_bytes, 8u * 6 * 4 * 2);
  EXPECT_GT(plan.peak_bytes, 8u * 6 * 4 * 2);
  EXPECT_THAT(plan.text(c), HasSubstr("estimated peak memory"));
}

TEST_F(RunnerTest, RunWritesOutputsAndAManifestThatChecksOut) {
  RunOutcome r = run_pipeline(config(), options());
  nlohmann::json m = nlohmann::json::parse(read_file(r.run_dir / "manifest.json"));
  EXPECT_EQ(m["status"], "complete");
  EXPECT_EQ(m["config_hash"], config().hash());
  EXPECT_EQ(m["input"]["files"][0]["sha256"], sha256_file(dir_ / "scan.nrrd"));
  ASSERT_EQ(m["stages"].size(), 2u);
  EXPECT_EQ(m["stages"][0]["name"], "load");
  EXPECT_EQ(m["stages"][0]["hash"].get<std::string>().size(), 64u);
  EXPECT_NE(m["stages"][0]["hash"], m["stages"][1]["hash"]);
  EXPECT_TRUE(m["versions"].contains("vtk"));
  std::set<std::string> paths;
  for (const auto& o : m["outputs"]) {
    paths.insert(o["path"]);
    EXPECT_EQ(o["sha256"], sha256_file(r.run_dir / o["path"].get<std::string>())) << o["path"];
    EXPECT_EQ(o["bytes"], std::filesystem::file_size(r.run_dir / o["path"].get<std::string>()));
  }
  EXPECT_TRUE(paths.count("config.resolved.yaml") && paths.count("metrics.json") && paths.count("hu_histogram.csv") &&
              paths.count("report/index.html"));
  nlohmann::json metrics = nlohmann::json::parse(read_file(r.run_dir / "metrics.json"));
  EXPECT_EQ(metrics["hu_statistics"]["voxel_count"], 192);
  EXPECT_NEAR(metrics["hu_statistics"]["band_fractions"]["bone"].get<double>(), 0.25, 1e-12);
  EXPECT_EQ(metrics["load"]["geometry"]["dims"][1], 6);
  EXPECT_THAT(read_file(r.run_dir / "report/index.html"), HasSubstr("<svg"));
}

TEST_F(RunnerTest, SameConfigRerunsAndOtherConfigNeedsForce) {
  run_pipeline(config(), options());
  EXPECT_NO_THROW(run_pipeline(config(), options()));
  EXPECT_THROW(run_pipeline(config({"hu_statistics.bin_width_hu=10"}), options()), ConfigError);
  EXPECT_NO_THROW(run_pipeline(config({"hu_statistics.bin_width_hu=10"}), options(true)));
}

TEST_F(RunnerTest, RefusesWhenThePlanExceedsMemoryUnlessForced) {
  RunOptions o = options();
  o.available_bytes_override = 1000;
  try {
    run_pipeline(config(), o);
    FAIL();
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--force"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "run"));  // refused before touching anything
  o.force = true;
  EXPECT_NO_THROW(run_pipeline(config(), o));
}

TEST_F(RunnerTest, FailedStageLeavesAFailedManifestNotAFinishedRun) {
  std::string bytes = read_file(dir_ / "scan.nrrd");
  ivorybill::testing::write_text(dir_ / "scan.nrrd", bytes.substr(0, bytes.size() - 20));  // truncated data
  EXPECT_THROW(run_pipeline(config(), options()), InvalidInputError);
  nlohmann::json m = nlohmann::json::parse(read_file(dir_ / "run/manifest.json"));
  EXPECT_EQ(m["status"], "failed");
  EXPECT_THAT(m["error"].get<std::string>(), HasSubstr("scan.nrrd"));
  EXPECT_TRUE(read_finished_manifest(dir_ / "run").is_null());
}

}  // namespace
}  // namespace ivorybill::pipeline
