// The Slurm executor against a real one-node Slurm started by scripts/slurm_local.sh in a scratch folder
// (root and Debian's slurm-wlm + munge needed; otherwise the test is skipped and says why). One test, so
// ctest never runs two of these clusters at once; its ports are drawn from the pid to stay clear of a
// cluster a developer left running on the script's default ports.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/error.h"
#include "pipeline/slurm_executor.h"
#include "pipeline/subprocess.h"
#include "support/local_slurm.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

using ::testing::HasSubstr;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SlurmCluster, ThrottledArrayRunsEveryTaskOnceAndFailuresAreCounted) {
  if (auto why = testing::missing_slurm_prerequisite(); !why.empty()) GTEST_SKIP() << "no local Slurm: " << why;
  testing::ScratchDir dir;
  testing::LocalSlurm slurm(dir / "slurm-state");
  ASSERT_TRUE(slurm.start_result().ok()) << "slurm_local.sh start " << slurm.start_result().describe() << "\n"
                                         << slurm.start_result().stderr_text;
  EXPECT_THAT(slurm.start_result().stdout_text,
              HasSubstr("export SLURM_CONF=" + (dir / "slurm-state/slurm.conf").string()));
  std::cout << "[ measure ] local Slurm start-up: " << slurm.start_seconds() << " s\n";
  // Started twice: the second start finds it running and only prints the export line.
  const auto again = std::chrono::steady_clock::now();
  const SubprocessResult second = slurm.start_again();
  EXPECT_TRUE(second.ok()) << second.stderr_text;
  EXPECT_THAT(second.stderr_text, HasSubstr("already running"));
  EXPECT_THAT(second.stdout_text, HasSubstr("export SLURM_CONF="));
  EXPECT_LT(seconds_since(again), 10.0);
  EXPECT_EQ(slurm.status().exit_code, 0);

  // 6 tasks, at most 2 at once: each writes its index into task-<i>.txt and its start/end times.
  const auto out = dir / "out";
  std::filesystem::create_directories(out);
  SlurmArrayRequest r;
  r.job_name = "ivb-six";
  r.task_count = 6;
  r.throttle = 2;
  r.work_dir = dir / "work";
  r.time_limit = "00:05:00";
  r.environment = {{"IVB_OUT", out.string()}};
  r.task_command = {"/bin/sh", "-c",
                    "s=$(date +%s.%N); sleep 1; printf '%s' \"$1\" > \"$IVB_OUT/task-$1.txt\"; "
                    "echo \"$s $(date +%s.%N)\" > \"$IVB_OUT/time-$1.txt\"",
                    "sh", "{index}"};
  const auto t0 = std::chrono::steady_clock::now();
  const auto wall0 = std::chrono::system_clock::now();
  const SlurmSubmission s = submit_slurm_array(r);
  ASSERT_EQ(s.job_ids.size(), 1u);
  std::size_t reports = 0;
  const SlurmWaitResult w = wait_for_slurm_jobs(s, 0.25, [&](std::string_view, double f) {
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    ++reports;
    return true;
  });
  const double array_seconds = seconds_since(t0);
  std::cout << "[ measure ] 6-task array, throttle 2, 1 s tasks, submit to all done: " << array_seconds << " s\n";
  EXPECT_EQ(w.done, 6u);
  EXPECT_EQ(w.failed, 0u);
  EXPECT_EQ(w.unknown, 0u);
  EXPECT_GE(reports, 2u);
  std::vector<std::pair<double, double>> spans;
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(slurp(out / ("task-" + std::to_string(i) + ".txt")), std::to_string(i)) << "task " << i;
    std::istringstream times(slurp(out / ("time-" + std::to_string(i) + ".txt")));
    double a = 0, b = 0;
    times >> a >> b;
    spans.emplace_back(a, b);
  }
  EXPECT_FALSE(std::filesystem::exists(out / "task-6.txt"));
  {
    const double submitted = std::chrono::duration<double>(wall0.time_since_epoch()).count();
    std::string starts;
    for (const auto& sp : spans) starts += fmt::format(" {:.2f}", sp.first - submitted);
    std::cout << "[ measure ] task starts after submission (s):" << starts << "\n";
  }
  // The throttle: no moment has more than 2 tasks running (each task's start is checked).
  for (const auto& [start, end] : spans) {
    const auto overlapping =
        std::count_if(spans.begin(), spans.end(), [&](const auto& o) { return o.first <= start && start < o.second; });
    EXPECT_LE(overlapping, 2) << "more than 2 tasks ran at once";
  }
  // 6 one-second tasks two at a time take at least 3 s.
  EXPECT_GE(array_seconds, 3.0);
  // Logs went to work/slurm/<job>_<task>.out.
  EXPECT_TRUE(std::filesystem::exists(r.work_dir / "slurm" / (s.job_ids[0] + "_5.out")));

  // Split into two arrays (MaxArraySize 2 for this request), in a folder with a space: the task of global
  // index 2 (task 0 of the second array, so the offset counts) fails and is named; the others are done.
  SlurmArrayRequest f = r;
  f.job_name = "ivb-fail";
  f.task_count = 3;
  f.throttle = 0;
  f.max_array_size = 2;
  f.work_dir = dir / "work with space";
  f.task_command = {"/bin/sh", "-c", "pwd > \"$IVB_OUT/pwd-$1.txt\"; test \"$1\" != 2", "sh", "{index}"};
  const SlurmSubmission fs = submit_slurm_array(f);
  ASSERT_EQ(fs.job_ids.size(), 2u);
  const SlurmWaitResult fw = wait_for_slurm_jobs(fs, 0.25, {});
  EXPECT_EQ(fw.done, 2u);
  EXPECT_EQ(fw.failed, 1u);
  using Failed = std::vector<std::pair<std::size_t, std::string>>;
  EXPECT_EQ(fw.failed_tasks, (Failed{{2, "FAILED"}}));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(slurp(out / ("pwd-" + std::to_string(i) + ".txt")), f.work_dir.string() + "\n") << "task " << i;
  }
  EXPECT_TRUE(std::filesystem::exists(f.work_dir / "slurm" / (fs.job_ids[1] + "_0.err")));

  // The real sbatch rejecting a partition: its message is quoted.
  SlurmArrayRequest bad = r;
  bad.partition = "nosuchpartition";
  try {
    submit_slurm_array(bad);
    ADD_FAILURE() << "sbatch accepted an unknown partition";
  } catch (const ResourceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("invalid partition"));
  }

  EXPECT_EQ(slurm.stop().exit_code, 0);
  EXPECT_NE(slurm.status().exit_code, 0) << "still running after stop";
  EXPECT_EQ(slurm.stop().exit_code, 0) << "stop is not idempotent";
}

}  // namespace
}  // namespace ivorybill
