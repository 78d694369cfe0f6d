// Running a sweep (sweep_config.h) into one folder (docs/sweeps.md):
//
//   OUT/sweep.lock     held for the sweep's lifetime: two sweeps never write into one folder
//   OUT/sweep.json     the expanded runs, written before any run starts
//   OUT/runs/<id>/     one ordinary run directory per run (its manifest written last)
//   OUT/cache/         the stage cache the runs share (unless the sweep file names another)
//   OUT/logs/<id>.log  what each run printed (local executor); OUT/slurm/ scripts and logs (Slurm)
//   OUT/results.csv, OUT/report/   rebuilt from the run folders at the end (sweep_results.h)
//
// Each run is a separate `ivorybill sweep SWEEP --out OUT --only-run I` process, started by the local
// executor (at most --jobs at once, within the memory budget) or by a Slurm array task. Resuming skips the
// runs whose manifest verifies (status complete, same configuration, every output's sha256 as recorded)
// and runs the others again in their own folders; no other run's files are touched.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "pipeline/local_executor.h"
#include "pipeline/sweep_config.h"

namespace ivorybill::pipeline {

struct SweepOptions {
  std::filesystem::path out;                                  // the sweep folder
  std::string executor = "local";                             // local | slurm
  int jobs = 1;                                               // local: runs at once
  int threads_per_run = 0;                                    // 0: local all cores / jobs, Slurm the sweep's cpus
  std::uint64_t memory_budget_bytes = 0;                      // local: 0 = the memory available now
  bool resume = false;                                        // continue a sweep already in `out`
  bool wait = true;                                           // slurm: wait for the array and gather the results
  std::filesystem::path self;                                 // the ivorybill executable the runs are started with
  std::string command_line;                                   // recorded in the lock
  std::function<bool(const LocalExecutorStatus&)> on_status;  // progress; false stops the sweep
};

struct SweepOutcome {
  std::size_t runs = 0, skipped = 0, complete = 0, failed = 0, pending = 0;
  std::filesystem::path results_csv, report;
  std::vector<std::string> slurm_job_ids;
  // --resume --no-wait while the last submission (OUT/slurm/jobs.json) still runs: its active jobs; nothing was
  // submitted (the runs they hold would run twice). With waiting, the sweep waits for them instead.
  std::vector<std::string> slurm_jobs_still_running;
};

// What `ivorybill sweep --dry-run` prints: the run count, the stage computations the runs share, the
// memory estimate per run, where it would write. Reads headers only.
std::string sweep_dry_run_text(const SweepConfig& sweep, const SweepOptions& options);

// Runs the sweep. Throws ConfigError (a sweep folder in use, a different sweep there, resume without one)
// before starting anything; a failing run does not stop the sweep (its row says failed and why).
SweepOutcome run_sweep(const SweepConfig& sweep, const SweepOptions& options);

// One run of the sweep into OUT/runs/<id>/ with the shared stage cache (what each worker process does).
// Returns 0 when the run completed, 1 when it failed; a failure before the run had a manifest is written to
// OUT/runs/<id>/sweep_failure.json.
int run_sweep_task(const SweepConfig& sweep, const std::filesystem::path& out, std::size_t index,
                   const std::string& command_line);

// True when runs/<id>/ holds a finished run of this configuration whose outputs all match their sha256.
bool run_verifies(const std::filesystem::path& run_dir, const std::string& config_hash);

}  // namespace ivorybill::pipeline
