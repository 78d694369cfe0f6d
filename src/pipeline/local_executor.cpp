#include "pipeline/local_executor.h"

#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"
#include "core/memory.h"
#include "pipeline/subprocess.h"

namespace ivorybill::pipeline {
namespace {

using clock = std::chrono::steady_clock;

constexpr const char* kParentVariable = "IVORYBILL_LOCAL_EXECUTOR_PID";

}  // namespace

void die_with_local_executor() {
  const char* parent = std::getenv(kParentVariable);
  if (!parent) return;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (std::to_string(::getppid()) != parent) ::_exit(1);  // the executor died before the request took effect
}

std::vector<LocalTaskOutcome> run_local_tasks(const std::vector<LocalTask>& tasks,
                                              const LocalExecutorOptions& options) {
  const std::uint64_t budget = options.memory_budget_bytes;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i].argv.empty()) throw Error(fmt::format("internal: task {} has no command", i));
    if (budget && tasks[i].memory_bytes > budget)
      throw ConfigError(
          fmt::format("task {} needs about {} of memory, more than the budget of {}; lower --jobs does "
                      "not help: give more memory or reduce the run",
                      i, format_bytes(tasks[i].memory_bytes), format_bytes(budget)));
  }
  const int jobs = std::max(1, options.jobs);
  std::vector<LocalTaskOutcome> out(tasks.size());
  std::map<std::size_t, Subprocess> running;
  std::uint64_t in_use = 0;
  std::size_t next = 0, done = 0, failed = 0;
  double finished_seconds = 0;
  const auto t0 = clock::now();
  auto last_status = t0;
  bool stopping = false;

  auto status = [&] {
    LocalExecutorStatus s;
    s.total = tasks.size();
    s.done = done;
    s.failed = failed;
    s.running = running.size();
    s.elapsed_seconds = std::chrono::duration<double>(clock::now() - t0).count();
    if (done + failed > 0) {
      const double per_task = finished_seconds / static_cast<double>(done + failed);
      const double left = static_cast<double>(tasks.size() - done - failed);
      s.eta_seconds = per_task * left / std::min<double>(jobs, std::max(1.0, left));
    }
    return s;
  };
  auto report = [&] {
    last_status = clock::now();
    if (options.on_status && !options.on_status(status()) && !stopping) {
      stopping = true;
      for (auto& [i, child] : running) child.terminate();
    }
  };

  while (done + failed < tasks.size()) {
    // Start what fits: a free slot and room in the memory budget (always room for one task).
    bool started_one = false;
    while (!stopping && next < tasks.size() && running.size() < static_cast<std::size_t>(jobs) &&
           (running.empty() || !budget || in_use + tasks[next].memory_bytes <= budget)) {
      const std::size_t i = next++;
      SubprocessOptions so;
      so.argv = tasks[i].argv;
      so.timeout_seconds = 0;
      so.environment = {{kParentVariable, std::to_string(::getpid())}};
      std::filesystem::create_directories(tasks[i].log.parent_path());
      so.stderr_file = tasks[i].log;
      so.stdout_file = std::filesystem::path(tasks[i].log).replace_extension(".out");
      running.emplace(i, Subprocess(so));
      out[i].started = true;
      in_use += tasks[i].memory_bytes;
      started_one = true;
    }
    if (started_one) report();
    if (running.empty()) break;  // stopping, or nothing left to start

    bool ended_one = false;
    for (auto it = running.begin(); it != running.end();) {
      if (!it->second.poll()) {
        ++it;
        continue;
      }
      const SubprocessResult r = it->second.wait();
      LocalTaskOutcome& o = out[it->first];
      o.exit_code = r.exit_code;
      o.signal = r.signal;
      o.seconds = r.seconds;
      finished_seconds += r.seconds;
      (r.ok() ? done : failed)++;
      in_use -= tasks[it->first].memory_bytes;
      it = running.erase(it);
      ended_one = true;
    }
    if (ended_one) {
      report();
      continue;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (clock::now() - last_status > std::chrono::seconds(1)) report();
  }
  return out;
}

}  // namespace ivorybill::pipeline
