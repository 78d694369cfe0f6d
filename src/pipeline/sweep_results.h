// The results of a sweep, rebuilt from its run folders every time (never appended): OUT/results.csv, one
// row per run; OUT/report/plots/ with each plotted metric against each swept numeric parameter; and
// OUT/report/index.html with the counts, the table, the plots and a thumbnail grid of the runs' dorsal views.
// A run's status comes from its folder alone: runs/<id>/manifest.json ("status", "error"), else
// runs/<id>/sweep_failure.json (failed), else pending — a folder without a manifest is never complete.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/sweep_config.h"

namespace ivorybill::pipeline {

inline constexpr const char* kSweepFailureFile = "sweep_failure.json";

// What one run folder says.
struct SweepRunResult {
  std::string status;                     // complete | failed | cancelled | running | pending
  std::string error;                      // the manifest's or sweep_failure.json's "error"; empty otherwise
  nlohmann::json manifest;                // null when there is none
  std::map<std::string, double> metrics;  // numeric leaves of metrics.json (complete runs only), dotted paths
};

// Reads runs/<id>/ of one run. `running`: the caller (the sweep driver) knows the run is in progress; that
// wins over what the folder holds, which is then a previous attempt's.
SweepRunResult read_sweep_run(const std::filesystem::path& run_dir, bool running = false);

struct SweepResultsSummary {
  std::size_t complete = 0, failed = 0, cancelled = 0, running = 0, pending = 0;
  std::filesystem::path csv;                 // OUT/results.csv
  std::filesystem::path report;              // OUT/report/index.html
  std::vector<std::string> columns;          // of results.csv, in order
  std::vector<std::string> plotted_metrics;  // in plot order
  std::vector<std::filesystem::path> plots;  // the PNG files written (an SVG beside each)
  std::vector<std::string> notes;            // e.g. a metric asked for in results.metrics that no run has
};

// Writes OUT/results.csv, OUT/report/plots/*.png|svg and OUT/report/index.html (atomic writes; plots of
// an earlier call that are not drawn again are removed). `running`: indices of runs in progress.
// Throws IOError.
SweepResultsSummary write_sweep_results(const SweepConfig& sweep, const std::filesystem::path& out,
                                        const std::set<std::size_t>& running = {});

// ---- pieces, exposed for tests and the driver ----

// RFC 4180: a field with a comma, double quote, CR or LF is quoted, its quotes doubled.
std::string csv_field(std::string_view text);

// Numeric leaves (numbers, not booleans) of nested objects as "a.b.c" -> value; arrays are skipped (per-bone
// and per-component lists would add hundreds of columns).
void flatten_numeric_metrics(const nlohmann::json& j, const std::string& prefix, std::map<std::string, double>& out);

// The default metrics to plot: numeric metrics that vary across the complete runs, at most `limit`, the
// surface accuracy metrics first (truth distances and volume errors, then other surface_metrics.*, then
// the rest); timings ("*.seconds") and metrics named like a swept parameter are left out.
std::vector<std::string> default_plot_metrics(const std::vector<SweepRunResult>& results,
                                              const std::vector<std::string>& parameter_paths, std::size_t limit = 12);

}  // namespace ivorybill::pipeline
