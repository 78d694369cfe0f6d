#include "pipeline/local_executor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

// Each task logs "+ ns" when it starts and "- ns" when it ends; the largest overlap is how many ran at once.
LocalTask logged_task(const testing::ScratchDir& dir, int i, std::uint64_t memory, const std::string& tail = "exit 0") {
  const std::string log = (dir / "events").string();
  return {{"/bin/sh", "-c",
           "echo \"+ $(date +%s%N)\" >> " + log + "; sleep 0.25; echo \"- $(date +%s%N)\" >> " + log + "; " + tail},
          memory,
          dir / "logs" / ("task" + std::to_string(i) + ".log")};
}

int most_at_once(const testing::ScratchDir& dir) {
  std::ifstream in(dir / "events");
  std::vector<std::pair<long long, int>> events;
  std::string sign;
  long long t;
  while (in >> sign >> t) events.emplace_back(t, sign == "+" ? 1 : -1);
  std::sort(events.begin(), events.end());
  int now = 0, most = 0;
  for (const auto& [time, d] : events) most = std::max(most, now += d);
  return most;
}

TEST(LocalExecutor, RunsAtMostJobsAtOnce) {
  testing::ScratchDir dir;
  std::vector<LocalTask> tasks;
  for (int i = 0; i < 6; ++i) tasks.push_back(logged_task(dir, i, 0));
  LocalExecutorOptions o;
  o.jobs = 2;
  const auto out = run_local_tasks(tasks, o);
  ASSERT_EQ(out.size(), 6u);
  for (const auto& r : out) EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(most_at_once(dir), 2);
}

TEST(LocalExecutor, NeverStartsWhatTheMemoryBudgetCannotHold) {
  testing::ScratchDir dir;
  std::vector<LocalTask> tasks;
  for (int i = 0; i < 4; ++i) tasks.push_back(logged_task(dir, i, 60));
  LocalExecutorOptions o;
  o.jobs = 4;
  o.memory_budget_bytes = 100;  // one 60-byte task fits, two do not
  run_local_tasks(tasks, o);
  EXPECT_EQ(most_at_once(dir), 1);

  tasks.push_back(logged_task(dir, 9, 101));
  EXPECT_THROW(run_local_tasks(tasks, o), ConfigError);
}

TEST(LocalExecutor, ReportsExitCodesSignalsAndCounts) {
  testing::ScratchDir dir;
  std::vector<LocalTask> tasks = {logged_task(dir, 0, 0), logged_task(dir, 1, 0, "exit 3"),
                                  logged_task(dir, 2, 0, "kill -9 $$")};
  LocalExecutorOptions o;
  o.jobs = 3;
  LocalExecutorStatus last;
  o.on_status = [&](const LocalExecutorStatus& s) {
    last = s;
    return true;
  };
  const auto out = run_local_tasks(tasks, o);
  EXPECT_EQ(out[0].exit_code, 0);
  EXPECT_EQ(out[1].exit_code, 3);
  EXPECT_EQ(out[2].signal, 9);
  EXPECT_EQ(last.done, 1u);
  EXPECT_EQ(last.failed, 2u);
  EXPECT_EQ(last.running, 0u);
  EXPECT_GE(out[1].seconds, 0.2);
}

TEST(LocalExecutor, StopsWhenAskedAndStartsNothingMore) {
  testing::ScratchDir dir;
  std::vector<LocalTask> tasks;
  for (int i = 0; i < 5; ++i) tasks.push_back(logged_task(dir, i, 0));
  LocalExecutorOptions o;
  o.jobs = 1;
  o.on_status = [](const LocalExecutorStatus& s) { return s.done < 1; };
  const auto out = run_local_tasks(tasks, o);
  EXPECT_TRUE(out[0].started);
  EXPECT_EQ(out[0].exit_code, 0);
  EXPECT_FALSE(out[4].started);
}

}  // namespace
}  // namespace ivorybill::pipeline
