// ivorybill sweep SWEEP.yaml [--out DIR] [--executor local|slurm] [--jobs N] [--resume] [--dry-run] ...
#include <tbb/global_control.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/progress_display.h"
#include "pipeline/sweep_runner.h"

namespace ivorybill::cli {
namespace {

struct SweepFlags {
  std::string sweep;
  std::string out;
  std::string executor = "local";
  int jobs = 1;
  double memory_gb = 0;
  bool resume = false, dry_run = false, force = false, no_wait = false;
  long long only_run = -1;
  int threads = 0;
  // Slurm settings that replace the sweep file's `slurm:` ones when given.
  std::optional<std::string> partition, time;
  std::optional<std::uint64_t> mem_mb;
  std::optional<int> cpus, throttle;
};

std::string clock_text(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  return s >= 3600 ? fmt::format("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
                   : fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace

Command add_sweep_command(CLI::App& app, const std::string& command_line) {
  auto f = std::make_shared<SweepFlags>();
  CLI::App* sub = app.add_subcommand("sweep",
                                     "run a parameter sweep (configs/sweep_*.yaml): many runs sharing a stage cache, "
                                     "locally in parallel or as a Slurm job array; results.csv and a report");
  sub->add_option("SWEEP", f->sweep, "sweep file (YAML), e.g. configs/sweep_thresholds.yaml")->required();
  sub->add_option("--out", f->out, "sweep folder (default sweeps/<sweep name>)");
  sub->add_option("--executor", f->executor, "local (processes on this machine) or slurm (one job array)")
      ->check(CLI::IsMember({"local", "slurm"}));
  sub->add_option("--jobs", f->jobs, "local: runs at once (default 1)")->check(CLI::Range(1, 256));
  sub->add_option("--memory-gb", f->memory_gb, "local: memory budget for the runs at once (default: what is available)")
      ->check(CLI::Range(0.01, 1e6));
  sub->add_flag("--resume", f->resume,
                "continue the sweep in --out: keep the runs whose outputs verify, redo the rest");
  sub->add_flag("--dry-run", f->dry_run, "print the runs, the shared stages and the memory estimate; run nothing");
  sub->add_flag("--force", f->force, "expand a sweep with more runs than its max_runs");
  sub->add_flag("--no-wait", f->no_wait, "slurm: submit and return; `--resume` later gathers the results");
  sub->add_option("--only-run", f->only_run, "run one run of the sweep (what each worker and Slurm task does)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--partition", f->partition, "slurm: partition (default: the sweep file's, else the cluster's)");
  sub->add_option("--time", f->time, "slurm: time limit per run, as sbatch --time takes (default: the sweep file's)");
  sub->add_option("--mem-mb", f->mem_mb,
                  "slurm: memory per run in MB (default: the sweep file's, else the plan's estimate)");
  sub->add_option("--cpus", f->cpus, "slurm: CPUs per run (default: the sweep file's)")->check(CLI::Range(1, 1024));
  sub->add_option("--throttle", f->throttle, "slurm: most runs at once, 0 no limit (default: the sweep file's)")
      ->check(CLI::Range(0, 1000000));
  sub->add_option("--threads", f->threads,
                  "worker threads per run (default: all cores / --jobs; Slurm: the sweep's cpus)")
      ->check(CLI::Range(1, 1024));

  return [=]() -> int {
    pipeline::SweepConfig sweep = pipeline::load_sweep(f->sweep, f->force);
    if (f->partition) sweep.slurm.partition = *f->partition;
    if (f->time) sweep.slurm.time = *f->time;
    if (f->mem_mb) sweep.slurm.mem_mb = *f->mem_mb;
    if (f->cpus) sweep.slurm.cpus = *f->cpus;
    if (f->throttle) sweep.slurm.throttle = *f->throttle;
    const std::filesystem::path out =
        f->out.empty() ? std::filesystem::path("sweeps") / sweep.name : std::filesystem::path(f->out);
    std::unique_ptr<tbb::global_control> threads;
    if (f->threads > 0)
      threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);
    if (f->only_run >= 0)
      return pipeline::run_sweep_task(sweep, out, static_cast<std::size_t>(f->only_run), command_line);

    pipeline::SweepOptions o;
    o.out = out;
    o.executor = f->executor;
    o.jobs = f->jobs;
    o.threads_per_run = f->threads;
    o.memory_budget_bytes = static_cast<std::uint64_t>(f->memory_gb * 1e9);
    o.resume = f->resume;
    o.wait = !f->no_wait;
    o.self = std::filesystem::read_symlink("/proc/self/exe");
    o.command_line = command_line;
    if (f->dry_run) {
      std::fputs(pipeline::sweep_dry_run_text(sweep, o).c_str(), stdout);
      return 0;
    }
    const bool terminal = ::isatty(2);
    std::size_t last_finished = static_cast<std::size_t>(-1);
    o.on_status = [&](const pipeline::LocalExecutorStatus& s) {
      const std::string line = fmt::format("sweep {}: {}/{} runs done, {} failed, {} running, {} elapsed{}", sweep.name,
                                           s.done, s.total, s.failed, s.running, clock_text(s.elapsed_seconds),
                                           s.eta_seconds >= 0 ? ", about " + clock_text(s.eta_seconds) + " left" : "");
      if (terminal)
        std::fprintf(stderr, "\r%-100s", line.c_str());
      else if (s.done + s.failed != last_finished)
        std::fprintf(stderr, "%s\n", line.c_str());
      last_finished = s.done + s.failed;
      return !interrupted();
    };
    const pipeline::SweepOutcome r = pipeline::run_sweep(sweep, o);
    if (terminal) std::fprintf(stderr, "\n");
    std::printf("sweep %s: %zu runs, %zu complete (%zu kept from before), %zu failed, %zu pending\n",
                sweep.name.c_str(), r.runs, r.complete, r.skipped, r.failed, r.pending);
    if (!r.slurm_job_ids.empty())
      std::printf("slurm jobs:   %s\n", fmt::format("{}", fmt::join(r.slurm_job_ids, " ")).c_str());
    if (!r.slurm_jobs_still_running.empty())
      std::printf("slurm jobs %s of the last submission still run: nothing submitted now; --resume again once they "
                  "have finished (squeue -j %s)\n",
                  fmt::format("{}", fmt::join(r.slurm_jobs_still_running, " ")).c_str(),
                  fmt::format("{}", fmt::join(r.slurm_jobs_still_running, ",")).c_str());
    std::printf("results:      %s\nreport:       %s\n", r.results_csv.string().c_str(), r.report.string().c_str());
    if (interrupted()) return 1;
    return r.failed ? 1 : 0;
  };
}

}  // namespace ivorybill::cli
