// The load stage's `calibrate` option: a scan stored as uint16 grey values (12.5 levels per HU, 0 at
// −1024 HU) is calibrated to HU from its histogram; `none`, two points and bad two points.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "pipeline/pipeline_config.h"
#include "pipeline/runner.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;

// A ball of soft tissue (+60 HU, radius 14 voxels) round a ball of bone (+700 HU, radius 6) in air, with
// 20 HU of deterministic noise, stored as uint16 12.5 (HU + 1024) in raw + JSON.
void write_grey_ball(const std::filesystem::path& raw) {
  const int nx = 40, ny = 38, nz = 36;
  std::string bytes;
  std::uint64_t state = 12345;
  auto noise = [&] {  // a sum of four uniforms: near-normal, sd 20 HU
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      sum += static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    }
    return sum * 20 / std::sqrt(4.0 / 12.0);
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double r = std::hypot(i - 19.5, j - 18.5, k - 17.5);
        const double hu = (r < 6 ? 700 : r < 14 ? 60 : -1000) + noise();
        const auto stored = static_cast<std::uint16_t>(std::nearbyint(12.5 * (hu + 1024)));
        bytes.append(reinterpret_cast<const char*>(&stored), 2);
      }
  write_file_atomic(raw, bytes);
  write_file_atomic(
      raw.string() + ".json",
      fmt::format(R"({{"dims": [{}, {}, {}], "spacing": [1, 1, 1], "scalar_type": "uint16"}})", nx, ny, nz));
}

class LoadCalibration : public ::testing::Test {
 protected:
  void SetUp() override {
    write_grey_ball(dir_ / "grey.raw");
    write_file_atomic(dir_ / "p.yaml", "pipeline: grey\ninput: grey.raw\nstages:\n  load: {}\n  thresholds: {}\n");
  }
  PipelineConfig config(const std::vector<std::string>& sets = {}) {
    ConfigOverrides o;
    o.sets = sets;
    return load_pipeline(dir_ / "p.yaml", o);
  }
  RunOutcome run(const std::vector<std::string>& sets = {}) {
    RunOptions o;
    o.out = dir_ / "run";
    o.force = true;
    o.command_line = "test";
    return run_pipeline(config(sets), o);
  }
  nlohmann::json metrics(const RunOutcome& r) { return nlohmann::json::parse(read_file(r.run_dir / "metrics.json")); }
  ivorybill::testing::ScratchDir dir_;
};

TEST_F(LoadCalibration, AutoCalibratesGreyValuesAndSaysSo) {
  const RunOutcome r = run();
  const nlohmann::json m = metrics(r);
  const nlohmann::json& c = m["load"]["calibration"];
  EXPECT_EQ(c["mode"], "auto");
  EXPECT_EQ(c["calibrated"], true);
  EXPECT_EQ(c["detected_hu"], false);
  EXPECT_EQ(c["stored_values_kept"], true);
  EXPECT_NEAR(c["air_stored"].get<double>(), 12.5 * 24, 12.5 * 4);
  EXPECT_NEAR(c["tissue_stored"].get<double>(), 12.5 * 1084, 12.5 * 4);
  EXPECT_NEAR(c["stored_to_hu"]["slope"].get<double>(), 0.08, 0.0008);
  EXPECT_NEAR(m["load"]["rescale"]["slope"].get<double>(), c["stored_to_hu"]["slope"].get<double>(), 1e-12);
  // The thresholds stage sees HU: its peaks at the calibration's two points.
  EXPECT_NEAR(m["thresholds"]["suggested"]["air_peak_hu"].get<double>(), -1000, 3);
  EXPECT_NEAR(m["thresholds"]["suggested"]["tissue_peak_hu"].get<double>(), 60, 3);
  bool warned = false;
  for (const auto& w : r.manifest["warnings"])
    warned = warned || w.get<std::string>().find("not HU") != std::string::npos;
  EXPECT_TRUE(warned) << r.manifest["warnings"].dump();
  EXPECT_THAT(read_file(r.run_dir / "report/index.html"), HasSubstr("HU calibration"));
}

TEST_F(LoadCalibration, TwoPointsGivenAsAMappingAreUsedAndWrittenBack) {
  const RunOutcome r = run({"load.calibrate={air: 300, tissue: 13550}"});
  const nlohmann::json c = metrics(r)["load"]["calibration"];
  EXPECT_EQ(c["mode"], "two_point");
  EXPECT_DOUBLE_EQ(c["stored_to_hu"]["slope"].get<double>(), 1060.0 / 13250.0);
  EXPECT_DOUBLE_EQ(c["air_stored"].get<double>(), 300.0);
  // The resolved configuration reads back to the same options.
  const std::string resolved = read_file(r.run_dir / "config.resolved.yaml");
  EXPECT_THAT(resolved, HasSubstr("calibrate: {air: 300, tissue: 13550}"));
  write_file_atomic(dir_ / "again.yaml", resolved);
  EXPECT_EQ(load_pipeline(dir_ / "again.yaml", {}).hash(), config({"load.calibrate={air: 300, tissue: 13550}"}).hash());
}

TEST_F(LoadCalibration, NoneTakesTheValuesAsTheyAreAndGreyValuesDoNotFitHu) {
  try {
    run({"load.calibrate=none"});
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("HU must lie within"));
  }
}

TEST_F(LoadCalibration, AirAboveTissueIsRefusedBeforeAnyWork) {
  try {
    plan_pipeline(config({"load.calibrate={air: 5000, tissue: 3000}"}));
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stages.load.calibrate: air 5000 must be below tissue 3000"));
    EXPECT_THAT(e.what(), HasSubstr("inverted contrast"));
  }
}

TEST_F(LoadCalibration, BadMappingsNameTheField) {
  auto problem = [&](const std::string& set) {
    try {
      config({set});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(problem("load.calibrate={air: 300}"), HasSubstr("field 'tissue' is missing"));
  EXPECT_THAT(problem("load.calibrate={air: 300, tisue: 2}"),
              HasSubstr("field 'tisue' is unknown (did you mean 'tissue'?)"));
  EXPECT_THAT(problem("load.calibrate={air: 300, tissue: high}"),
              HasSubstr("field 'tissue' is 'high'; expected a number"));
  EXPECT_THAT(problem("load.calibrate=automatic"),
              HasSubstr("one of auto or none, or a mapping {air: number, tissue: number}"));
}

}  // namespace
}  // namespace ivorybill::pipeline
