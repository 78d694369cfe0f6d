// `ivorybill sweep` end to end with the local executor: runs in parallel share the stage cache and give
// what separate runs give; a failing run is a row, not the end; a sweep killed with SIGKILL and resumed
// keeps every finished run untouched and completes the rest; one folder, one sweep.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hash.h"
#include "core/image.h"
#include "io/nrrd_writer.h"
#include "support/ball_scan.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// A ball of soft tissue round a ball of bone, a reconstruction pipeline without pictures, and a sweep.
class SweepCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::write_ball_scan(dir_ / "scan.nrrd");
    testing::write_text(dir_ / "p.yaml", testing::ball_pipeline());
  }
  void write_sweep(const std::string& grid) {
    testing::write_text(dir_ / "s.yaml", "sweep: ball\npipeline: p.yaml\ngrid:\n" + grid);
  }
  std::string sweep(const std::string& flags) const {
    return testing::ivorybill_bin().string() + " sweep " + (dir_ / "s.yaml").string() + " --out " +
           (dir_ / "out").string() + " " + flags + " 2>&1";
  }
  static std::vector<std::map<std::string, std::string>> read_csv(const fs::path& file) {
    std::ifstream in(file);
    std::string line;
    std::vector<std::string> header;
    std::vector<std::map<std::string, std::string>> rows;
    auto split = [](const std::string& l) {  // the test's cells hold no quotes or commas
      std::vector<std::string> cells;
      std::string cell;
      for (char c : l) {
        if (c == ',') cells.push_back(cell), cell.clear();
        else cell += c;
      }
      cells.push_back(cell);
      return cells;
    };
    std::getline(in, line);
    header = split(line);
    while (std::getline(in, line)) {
      const auto cells = split(line);
      std::map<std::string, std::string> row;
      for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
      rows.push_back(row);
    }
    return rows;
  }
  nlohmann::json manifest(const std::string& id) const {
    return nlohmann::json::parse(read_file(dir_ / "out/runs" / id / "manifest.json"));
  }
  static std::string output_sha(const nlohmann::json& m, const std::string& path) {
    for (const auto& o : m["outputs"])
      if (o["path"] == path) return o["sha256"];
    return "";
  }
  testing::ScratchDir dir_;
};

TEST_F(SweepCommand, ParallelRunsShareTheCacheAndMatchSeparateRuns) {
  write_sweep("  thresholds.air_tissue_hu: [-600, -480]\n  skin_surface.smoothing_iterations: [0, 10, 20]\n");
  const auto dry = testing::run_command(sweep("--dry-run"));
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_THAT(dry.output, HasSubstr("6 runs"));
  EXPECT_THAT(dry.output, HasSubstr("48 without the cache, 27 with it"));
  const auto slurm_dry = testing::run_command(sweep("--dry-run --executor slurm --partition long --cpus 3 --throttle 4"));
  EXPECT_THAT(slurm_dry.output, HasSubstr("at most 4 tasks at once; partition long, time 01:00:00, 3 CPUs"));

  const auto r = testing::run_command(sweep("--jobs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = read_csv(dir_ / "out/results.csv");
  ASSERT_EQ(rows.size(), 6u);
  std::map<std::string, int> computed;  // stage -> runs that computed it
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("status"), "complete") << i;
    const nlohmann::json m = manifest(rows[i].at("run_id"));  // named: a range over a temporary's member dangles
    for (const auto& s : m["stages"])
      if (s.value("cache", "") == "computed") ++computed[s["name"].get<std::string>()];
  }
  EXPECT_EQ(rows[0].at("thresholds.air_tissue_hu"), "-600");
  EXPECT_EQ(rows[5].at("skin_surface.smoothing_iterations"), "20");
  EXPECT_EQ(computed["load"], 0);  // not cached: every run reads the scan
  EXPECT_EQ(computed["hu_statistics"], 1);
  EXPECT_EQ(computed["skeleton_surface"], 2);  // one per threshold
  EXPECT_EQ(computed["skin_surface"], 6);

  // Run 4 (-480 HU, 10 iterations) by hand, without the cache: the same surfaces, bit for bit.
  const auto alone = testing::run_command(testing::ivorybill_bin().string() + " run " + (dir_ / "p.yaml").string() +
                                          " --out " + (dir_ / "alone").string() +
                                          " --set thresholds.air_tissue_hu=-480 --set skin_surface.smoothing_iterations=10 2>&1");
  ASSERT_EQ(alone.exit_code, 0) << alone.output;
  const auto m_alone = nlohmann::json::parse(read_file(dir_ / "alone/manifest.json"));
  EXPECT_EQ(output_sha(m_alone, "skin.vtp"), output_sha(manifest("run-0004"), "skin.vtp"));
  EXPECT_EQ(output_sha(m_alone, "skeleton.vtp"), output_sha(manifest("run-0004"), "skeleton.vtp"));
  EXPECT_TRUE(fs::exists(dir_ / "out/report/index.html"));

  // The folder holds this sweep now: starting again needs --resume, which keeps every run.
  const auto again = testing::run_command(sweep("--jobs 2"));
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_THAT(again.output, HasSubstr("--resume"));
  const auto resumed = testing::run_command(sweep("--resume"));
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("6 complete (6 kept from before)"));

  // A worker of this sweep started after the file changed refuses: its run number would mean another run.
  write_sweep("  thresholds.air_tissue_hu: [-600, -480]\n  skin_surface.smoothing_iterations: [0, 10, 30]\n");
  const auto stale = testing::run_command(sweep("--only-run 5"));
  EXPECT_EQ(stale.exit_code, 1) << stale.output;
  EXPECT_THAT(read_file(dir_ / "out/runs/run-0005/sweep_failure.json"), HasSubstr("no longer expands to the sweep"));
}

TEST_F(SweepCommand, AFailingRunIsARowAndTheSweepGoesOn) {
  // 3000 HU: nothing is tissue, the skin mask is empty and that run fails on its data.
  write_sweep("  thresholds.air_tissue_hu: [-480, 3000]\n");
  const auto r = testing::run_command(sweep("--jobs 2"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const auto rows = read_csv(dir_ / "out/results.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("status"), "complete");
  EXPECT_EQ(rows[1].at("status"), "failed");
  EXPECT_FALSE(rows[1].at("error").empty());
  EXPECT_THAT(r.output, HasSubstr("1 complete"));
}

TEST_F(SweepCommand, ResumeAfterSigkillKeepsFinishedRunsAndCompletesTheRest) {
  write_sweep("  skin_surface.smoothing_iterations: [0, 5, 10, 15, 20, 25, 30, 35]\n");
  pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::setpgid(0, 0);
    ::execl("/bin/sh", "sh", "-c", ("exec " + sweep("--jobs 1") + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill the sweep (driver and its runs: the whole process group) once three runs have finished.
  auto finished = [&] {
    std::vector<std::string> ids;
    if (!fs::exists(dir_ / "out/runs")) return ids;
    for (const auto& d : fs::directory_iterator(dir_ / "out/runs"))
      if (fs::exists(d.path() / "manifest.json")) ids.push_back(d.path().filename());
    return ids;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (finished().size() < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(-child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep ended before it was killed";

  // Every folder that looks finished verifies; keep the finished manifests to compare after the resume.
  std::map<std::string, std::string> before;
  for (const auto& id : finished()) {
    const std::string text = read_file(dir_ / "out/runs" / id / "manifest.json");
    const auto m = nlohmann::json::parse(text);
    ASSERT_EQ(m["status"], "complete") << id;
    for (const auto& o : m["outputs"])
      EXPECT_EQ(sha256_file(dir_ / "out/runs" / id / o["path"].get<std::string>()), o["sha256"]) << id << " " << o["path"];
    before[id] = sha256_hex(text);
  }
  ASSERT_GE(before.size(), 3u);
  ASSERT_LT(before.size(), 8u) << "every run had finished before the kill";

  const auto r = testing::run_command(sweep("--jobs 2 --resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr(fmt::format("8 complete ({} kept from before)", before.size())));
  for (const auto& [id, sha] : before)
    EXPECT_EQ(sha256_hex(read_file(dir_ / "out/runs" / id / "manifest.json")), sha) << id << " was redone";
  const auto rows = read_csv(dir_ / "out/results.csv");
  ASSERT_EQ(rows.size(), 8u);
  for (const auto& row : rows) EXPECT_EQ(row.at("status"), "complete") << row.at("run_id");
}

TEST_F(SweepCommand, OneSweepAtATimeInAFolder) {
  write_sweep("  skin_surface.smoothing_iterations: [0, 10]\n");
  fs::create_directories(dir_ / "out");
  const int fd = ::open((dir_ / "out/sweep.lock").c_str(), O_CREAT | O_RDWR, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const auto r = testing::run_command(sweep(""));
  ::close(fd);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("in use by another sweep"));
  EXPECT_FALSE(fs::exists(dir_ / "out/runs"));
}

TEST_F(SweepCommand, SlurmWithoutSbatchSaysSoAndRunsNothing) {
  write_sweep("  skin_surface.smoothing_iterations: [0, 10]\n");
  const auto r = testing::run_command("env PATH=/nonexistent " + sweep("--executor slurm"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("sbatch"));
  EXPECT_THAT(r.output, HasSubstr("--executor local"));
  EXPECT_FALSE(fs::exists(dir_ / "out/runs/run-0000/manifest.json"));
}

// --no-wait submits and returns; a --resume while those Slurm jobs still run submits nothing (their runs would
// run twice, into the same folders) and says which jobs run; once they have finished, the runs they did not
// complete are submitted again. Fake sbatch/squeue/scontrol on PATH: sbatch counts its calls and prints a job id,
// squeue prints what the file `states` holds.
TEST_F(SweepCommand, ResumeWhileTheSlurmJobsStillRunSubmitsNothing) {
  write_sweep("  skin_surface.smoothing_iterations: [0, 10]\n");
  const fs::path bin = dir_ / "fake_slurm";
  fs::create_directories(bin);
  const auto command = [&](const std::string& name, const std::string& body) {
    testing::write_text(bin / name, "#!/bin/sh\n" + body + "\n");
    fs::permissions(bin / name, fs::perms::owner_all);
  };
  const fs::path calls = dir_ / "sbatch_calls", states = dir_ / "states";
  command("sbatch", "echo x >> '" + calls.string() + "'; echo 42");
  command("squeue", "cat '" + states.string() + "'");
  command("scontrol", "exit 1");
  const auto sbatch_calls = [&] {
    std::ifstream in(calls);
    return static_cast<int>(std::count(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>(), '\n'));
  };
  const std::string slurm = "env PATH=" + bin.string() + ":/usr/bin:/bin ";
  const auto first = testing::run_command(slurm + sweep("--executor slurm --no-wait"));
  EXPECT_THAT(first.output, HasSubstr("slurm jobs:   42")) << first.output;
  EXPECT_EQ(sbatch_calls(), 1);
  EXPECT_TRUE(fs::exists(dir_ / "out/slurm/jobs.json"));

  testing::write_text(states, "42_0|RUNNING\n42_1|PENDING\n");
  const auto resumed = testing::run_command(slurm + sweep("--executor slurm --no-wait --resume"));
  EXPECT_THAT(resumed.output, HasSubstr("slurm jobs 42 of the last submission still run: nothing submitted now"))
      << resumed.output;
  EXPECT_EQ(sbatch_calls(), 1);

  // Finished (the fake ran nothing, so neither run is complete): both are submitted again.
  testing::write_text(states, "42_0|COMPLETED\n42_1|FAILED\n");
  const auto again = testing::run_command(slurm + sweep("--executor slurm --no-wait --resume"));
  EXPECT_THAT(again.output, HasSubstr("slurm jobs:   42")) << again.output;
  EXPECT_EQ(sbatch_calls(), 2);

  // A jobs.json that is not JSON is named, with what to do.
  testing::write_text(dir_ / "out/slurm/jobs.json", "{not json");
  const auto broken = testing::run_command(slurm + sweep("--executor slurm --no-wait --resume"));
  EXPECT_NE(broken.exit_code, 0);
  EXPECT_THAT(broken.output, HasSubstr("jobs.json: not JSON")) << broken.output;
  EXPECT_EQ(sbatch_calls(), 2);
}

}  // namespace
}  // namespace ivorybill
