// The same sweep through a real one-node Slurm (scripts/slurm_local.sh) and through the local executor
// gives the same results.csv, value for value. Skipped, saying why, where Slurm cannot be started.
#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/image.h"
#include "io/nrrd_writer.h"
#include "support/ball_scan.h"
#include "support/local_slurm.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::vector<std::vector<std::string>> read_csv(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells(1);
    for (char c : line) {  // no quoted cells here
      if (c == ',')
        cells.emplace_back();
      else
        cells.back().push_back(c);
    }
    rows.push_back(cells);
  }
  return rows;
}

TEST(SweepSlurm, SlurmAndLocalExecutorsGiveTheSameResults) {
  if (auto why = testing::missing_slurm_prerequisite(); !why.empty()) GTEST_SKIP() << "no local Slurm: " << why;
  testing::ScratchDir dir;
  testing::write_ball_scan(dir / "scan.nrrd");
  testing::write_text(dir / "p.yaml", testing::ball_pipeline());
  testing::write_text(dir / "s.yaml",
                      "sweep: ball\npipeline: p.yaml\ngrid:\n  thresholds.air_tissue_hu: [-600, -480]\n"
                      "  skin_surface.smoothing_iterations: [0, 10]\nslurm: {cpus: 1, throttle: 2, time: \"00:10:00\"}\n");
  testing::LocalSlurm slurm(dir / "slurm-state");
  ASSERT_TRUE(slurm.start_result().ok()) << slurm.start_result().describe() << "\n" << slurm.start_result().stderr_text;

  // One thread per run on both sides: parallel sums may round differently with another thread count.
  const std::string sweep = testing::ivorybill_bin().string() + " sweep " + (dir / "s.yaml").string() + " --threads 1";
  const auto local = testing::run_command(sweep + " --jobs 2 --out " + (dir / "local").string() + " 2>&1");
  ASSERT_EQ(local.exit_code, 0) << local.output;
  const auto cluster = testing::run_command(sweep + " --executor slurm --out " + (dir / "slurm").string() + " 2>&1");
  ASSERT_EQ(cluster.exit_code, 0) << cluster.output;
  EXPECT_THAT(cluster.output, HasSubstr("slurm jobs:"));
  EXPECT_THAT(cluster.output, HasSubstr("4 complete"));

  const auto a = read_csv(dir / "local/results.csv");
  const auto b = read_csv(dir / "slurm/results.csv");
  ASSERT_EQ(a.size(), 5u);
  ASSERT_EQ(b.size(), a.size());
  ASSERT_EQ(a[0], b[0]) << "the same columns";
  std::size_t compared = 0;
  for (std::size_t c = 0; c < a[0].size(); ++c) {
    const std::string& column = a[0][c];
    if (column == "wall_seconds" || column == "peak_rss_bytes" || column.rfind("seconds.", 0) == 0 ||
        column.find(".seconds") != std::string::npos)
      continue;  // timings differ by nature
    for (std::size_t r = 1; r < a.size(); ++r) EXPECT_EQ(a[r][c], b[r][c]) << column << " run " << r - 1;
    ++compared;
  }
  EXPECT_GT(compared, 20u);
  // The runs ran as array tasks: each manifest names its --only-run, and the job script is kept.
  const auto m = nlohmann::json::parse(read_file(dir / "slurm/runs/run-0003/manifest.json"));
  EXPECT_THAT(m["command_line"].get<std::string>(), HasSubstr("--only-run 3"));
  bool script = false;
  for (const auto& f : fs::directory_iterator(dir / "slurm/slurm")) script |= f.path().extension() == ".sh";
  EXPECT_TRUE(script);

  // Resumed through Slurm with one run lost: the array holds only that run, the others are kept.
  fs::remove(dir / "slurm/runs/run-0002/manifest.json");
  const auto resumed = testing::run_command(sweep + " --executor slurm --resume --out " + (dir / "slurm").string() + " 2>&1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("4 complete (3 kept from before)"));
  const auto again = read_csv(dir / "slurm/results.csv");
  ASSERT_EQ(again.size(), 5u);
  EXPECT_EQ(again[3][1], "complete");
  const auto m2 = nlohmann::json::parse(read_file(dir / "slurm/runs/run-0002/manifest.json"));
  EXPECT_THAT(m2["command_line"].get<std::string>(), HasSubstr("--only-run 2"));
}

}  // namespace
}  // namespace ivorybill
