// Notebook 05 — parameter sweeps: how the skin's accuracy depends on the threshold and the smoothing,
// measured over a grid of runs that share what they can (the thesis chose one Amira threshold by eye).
//
// Input:  data_samples/phantom_sample/tucked (CT and truth) through pipelines/reconstruct.yaml.
// Output: in the folder given as second argument (default: notebook_05_out/): sweep.yaml, and the sweep
//         folder sweep/ with runs/, results.csv and report/index.html (table, plots, thumbnails).
// Run: build/notebooks/notebook_05_sweeps <repository root> [output folder]
// The runs are started as `ivorybill sweep ... --only-run I` processes: the ivorybill command is looked for
// beside this notebook's build folder (build/bin/ivorybill).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "pipeline/sweep_config.h"
#include "pipeline/sweep_results.h"
#include "pipeline/sweep_runner.h"

using namespace ivorybill;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const fs::path root = fs::absolute(argc > 1 ? argv[1] : ".");
  const fs::path out = fs::absolute(argc > 2 ? argv[2] : "notebook_05_out");
  fs::remove_all(out / "sweep");
  fs::create_directories(out);

  // 1. The sweep: two skin thresholds around the suggested -471 HU, against three smoothing settings. The
  //    runs make no pictures of their own (most of a run's time); the sweep report renders one small dorsal
  //    view per run from its surfaces instead.
  const fs::path file = out / "sweep.yaml";
  write_file_atomic(file, "sweep: notebook_thresholds\n"
                          "pipeline: " + (root / "pipelines/reconstruct.yaml").string() + "\n"
                          "set: {qa_images.enabled: false}\n"
                          "grid:\n"
                          "  thresholds.air_tissue_hu: [-525, -425]\n"
                          "  skin_surface.smoothing_iterations: [0, 10, 30]\n"
                          "results: {metrics: [surface_metrics.truth.skin.distance.p95_mm, "
                          "surface_metrics.truth.skin.volume_error_percent]}\n");
  const pipeline::SweepConfig sweep = pipeline::load_sweep(file);

  pipeline::SweepOptions o;
  o.out = out / "sweep";
  o.jobs = 2;
  o.self = fs::read_symlink("/proc/self/exe").parent_path().parent_path() / "bin" / "ivorybill";
  o.command_line = "notebook 05";
  if (!fs::exists(o.self)) {
    std::fprintf(stderr, "notebook 05: %s not found; build the ivorybill target first\n", o.self.c_str());
    return 1;
  }

  // 2. Before running: how many runs, which stages they share.
  std::fputs(pipeline::sweep_dry_run_text(sweep, o).c_str(), stdout);

  // 3. Run them, two at a time, with one stage cache.
  const pipeline::SweepOutcome r = pipeline::run_sweep(sweep, o);
  std::printf("\n%zu runs: %zu complete, %zu failed\n", r.runs, r.complete, r.failed);

  // 4. What each run computed and what it took from the cache.
  std::map<std::string, int> computed, reused;
  for (const auto& run : sweep.runs) {
    const auto m = nlohmann::json::parse(read_file(o.out / "runs" / run.id / "manifest.json"));
    for (const auto& s : m["stages"]) (s.value("cache", "") == "hit" ? reused : computed)[s["name"]]++;
  }
  std::printf("\n%-18s %9s %9s\n", "stage", "computed", "reused");
  for (const auto& [name, n] : computed) std::printf("%-18s %9d %9d\n", name.c_str(), n, reused[name]);

  // 5. The answer: skin accuracy against the truth for each threshold and smoothing.
  std::printf("\n%10s %10s %14s %16s\n", "HU", "smoothing", "skin p95 (mm)", "volume error %");
  for (const auto& run : sweep.runs) {
    const pipeline::SweepRunResult res = pipeline::read_sweep_run(o.out / "runs" / run.id);
    auto metric = [&](const std::string& k) { return res.metrics.count(k) ? res.metrics.at(k) : std::nan(""); };
    std::printf("%10s %10s %14.3f %16.3f\n", run.parameter("thresholds.air_tissue_hu").c_str(),
                run.parameter("skin_surface.smoothing_iterations").c_str(),
                metric("surface_metrics.truth.skin.distance.p95_mm"),
                metric("surface_metrics.truth.skin.volume_error_percent"));
  }
  std::printf("\nresults: %s\nreport:  %s\n", r.results_csv.c_str(), r.report.c_str());
  return r.failed == 0 && r.complete == sweep.runs.size() ? 0 : 1;
}
