// A run killed halfway (SIGKILL: no handler, no cleanup) must never leave a directory that looks
// finished, and must not leave the directory locked for the next run.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

TEST(RunInterrupted, KilledRunLeavesNoManifestAndNoLock) {
  testing::ScratchDir dir;
  // 1024 x 1024 x 515 int16 (the thesis's tucked scan size, 1.08 GB) as a sparse file: cheap to make,
  // but reading and hashing it keeps a run busy for a few seconds.
  const std::string header =
      "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 1024 1024 515\n"
      "space directions: (0.26,0,0) (0,0.26,0) (0,0,0.518)\nspace origin: (0,0,0)\nendian: little\nencoding: raw\n\n";
  testing::write_text(dir / "big.nrrd", header);
  std::filesystem::resize_file(dir / "big.nrrd", header.size() + 1024ull * 1024 * 515 * 2);
  testing::write_text(dir / "p.yaml", "pipeline: r\ninput: big.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n");
  const std::string run =
      testing::ivorybill_bin().string() + " run " + (dir / "p.yaml").string() + " --out " + (dir / "run").string();

  ASSERT_EQ(testing::run_command(run).exit_code, 0);
  ASSERT_TRUE(std::filesystem::exists(dir / "run/manifest.json"));

  pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + run + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the rerun has taken the directory (the old manifest is gone), then kill it mid-work.
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::filesystem::exists(dir / "run/manifest.json") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed; the test needs a bigger input";

  EXPECT_FALSE(std::filesystem::exists(dir / "run/manifest.json"));
  // The kernel released the lock with the process: the next run goes through and finishes.
  EXPECT_EQ(testing::run_command(run).exit_code, 0);
  auto m = nlohmann::json::parse(read_file(dir / "run/manifest.json"));
  EXPECT_EQ(m["status"], "complete");
}

// SIGTERM (as a batch system sends it) stops a run cleanly at its next progress report: exit 1 within a
// few seconds, a manifest that says the run was cancelled, and the directory free for the next run.
TEST(RunInterrupted, TerminatedRunStopsCleanlyWithACancelledManifest) {
  testing::ScratchDir dir;
  const std::string header =
      "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 1024 1024 515\n"
      "space directions: (0.26,0,0) (0,0.26,0) (0,0,0.518)\nspace origin: (0,0,0)\nendian: little\nencoding: raw\n\n";
  testing::write_text(dir / "big.nrrd", header);
  std::filesystem::resize_file(dir / "big.nrrd", header.size() + 1024ull * 1024 * 515 * 2);
  testing::write_text(dir / "p.yaml", "pipeline: r\ninput: big.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n");
  const std::string run =
      testing::ivorybill_bin().string() + " run " + (dir / "p.yaml").string() + " --out " + (dir / "run").string();

  pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + run + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the run has its directory (the lock file), then terminate it mid-work.
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!std::filesystem::exists(dir / "run/.lock") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto signalled = std::chrono::steady_clock::now();
  ::kill(child, SIGTERM);
  int status = 0;
  ::waitpid(child, &status, 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  ASSERT_TRUE(WIFEXITED(status)) << "ended by a signal, not by stopping";
  ASSERT_NE(WEXITSTATUS(status), 0) << "the run finished before it could be terminated; the test needs a bigger input";
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_LT(seconds, 10.0);
  auto m = nlohmann::json::parse(read_file(dir / "run/manifest.json"));
  EXPECT_EQ(m["status"], "cancelled");
  EXPECT_THAT(m["error"].get<std::string>(), ::testing::HasSubstr("cancelled during"));
  EXPECT_EQ(testing::run_command(run).exit_code, 0);
}

}  // namespace
}  // namespace ivorybill
