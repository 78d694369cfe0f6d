// Runs independent tasks as child processes on this machine: at most `jobs` at once, and never more at
// once than the memory budget holds by the tasks' own estimates (a task waits while starting it would
// exceed the budget). Each child writes its output to its own log files and runs in its own process group. Children are
// separate processes, not threads, so a crash, an abort or an out-of-memory kill of one run is that run's failure and
// the sweep goes on.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace ivorybill::pipeline {

struct LocalTask {
  std::vector<std::string> argv;   // argv[0] is the program (a path)
  std::uint64_t memory_bytes = 0;  // estimated peak
  std::filesystem::path log;       // stderr; stdout goes beside it with the extension .out
};

struct LocalTaskOutcome {
  int exit_code = -1;  // -1 when killed by a signal or not started
  int signal = 0;      // the signal that ended it, 0 if none
  double seconds = 0;
  bool started = false;
};

struct LocalExecutorStatus {
  std::size_t total = 0, done = 0, failed = 0, running = 0;
  double elapsed_seconds = 0;
  double eta_seconds = -1;  // -1 until a task has finished
};

struct LocalExecutorOptions {
  int jobs = 1;
  std::uint64_t memory_budget_bytes = 0;  // 0: no budget
  // Called when a task starts or ends and about once a second; returning false stops: running children
  // get SIGTERM, nothing more is started.
  std::function<bool(const LocalExecutorStatus&)> on_status;
};

// In a child started by run_local_tasks: ask the kernel to kill this process when the executor dies (a
// SIGKILLed sweep leaves no orphan still writing into a run folder that a resumed sweep will want).
// Does nothing in a process the executor did not start.
void die_with_local_executor();

// Throws ConfigError before starting anything when one task alone needs more than the budget.
// Returns one outcome per task, in order.
std::vector<LocalTaskOutcome> run_local_tasks(const std::vector<LocalTask>& tasks, const LocalExecutorOptions& options);

}  // namespace ivorybill::pipeline
