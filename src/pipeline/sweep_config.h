// A sweep file, read strictly (docs/sweeps.md): a base pipeline, the inputs, fixed options and the axes
// over option paths, expanded into the list of runs. Every problem is collected and reported together,
// each naming the file, the line, the key path, the value and what is allowed, before any work starts.
//
//   sweep: thresholds
//   pipeline: ../pipelines/reconstruct.yaml          # relative to this file
//   inputs: [../data_samples/*/tucked/ct.nrrd]       # optional; globs in the last components
//   set: {qa_images.all_views: false}                # optional; every run
//   grid:                                            # optional; every combination, last axis fastest
//     thresholds.air_tissue_hu: [-600, -500, -400, -300]
//     skin_surface.smoothing_iterations: {from: 0, to: 30, step: 10}
//   zip:                                             # optional; varied together (equal lengths)
//     skin_surface.decimate_reduction: [0.3, 0.5]
//     skeleton_surface.decimate_reduction: [0.3, 0.5]
//   max_runs: 1000
//   results: {metrics: [surface_metrics.truth.skin.distance.p95_mm]}
//   slurm: {partition: "", time: "01:00:00", mem_mb: 0, cpus: 2, throttle: 0}
//   cache: {dir: "", max_gb: 20}
//
// Runs = inputs x (product of the grid axes) x (zip length), inputs outermost, then the grid axes in file
// order (the last fastest), then the zip. Option paths are "stage.key" of the base pipeline, or
// "family.key" for every stage named *_family ("surface.method" sets skin_surface and skeleton_surface).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline_config.h"

namespace ivorybill::pipeline {

struct SweepConfig;

struct SweepRun {
  std::size_t index = 0;        // position in expansion order, from 0
  std::string id;               // "run-0000" (sweep_run_id)
  std::filesystem::path input;  // absolute
  // One entry per swept path, in SweepConfig::parameter_paths order: path -> value as YAML text ("-500",
  // "flying_edges", "[1, 1, 2]", "~"), exactly what `--set path=value` would take.
  std::vector<std::pair<std::string, std::string>> parameters;

  // The run's input, the sweep's fixed sets, then its parameters (so a parameter wins over nothing: a
  // path is never both fixed and swept).
  ConfigOverrides overrides(const SweepConfig& sweep) const;
  // The value text of `path`, or "" when it is not swept.
  std::string parameter(const std::string& path) const;
};

struct SlurmSettings {
  std::string partition;          // empty: the site's default partition
  std::string time = "01:00:00";  // per array task, a Slurm time ("MM", "HH:MM:SS", "D-HH:MM", ...)
  std::uint64_t mem_mb = 0;       // per task, MB; 0: from the plan's memory estimate
  int cpus = 2;                   // per task
  int throttle = 0;               // most tasks running at once (--array=...%throttle); 0: no limit
};

struct SweepConfig {
  std::filesystem::path file;      // the sweep file, absolute
  std::filesystem::path pipeline;  // the base pipeline file, absolute
  std::string pipeline_sha256;     // of the base pipeline file's content (part of hash())
  std::string name;
  std::string description;
  std::vector<std::filesystem::path> inputs;  // expanded and absolute, in run order
  std::vector<std::string> fixed_sets;        // "stage.key=value" for every run, in file order
  std::vector<std::string> parameter_paths;   // swept paths: the grid axes in file order, then the zip paths
  std::vector<std::string> zip_paths;         // the subset of parameter_paths varied together
  std::vector<SweepRun> runs;
  std::size_t max_runs = 1000;
  std::vector<std::string> result_metrics;  // metrics to plot (dotted paths in metrics.json); empty: default set
  SlurmSettings slurm;
  std::filesystem::path cache_dir;                 // absolute; empty: OUT/cache
  std::uint64_t cache_max_bytes = 20'000'000'000;  // bytes (max_gb x 10^9)

  // What sweep.json holds: format, name, description, files, fixed sets, paths, settings, hash and the
  // runs ({index, id, input, parameters: {path: value text}}).
  nlohmann::json to_json() const;
  // sha256 over what decides the runs' results: the base pipeline's path and content, the fixed sets and
  // every run's id, input and parameters. Not the description, max_runs, results, slurm or cache settings,
  // so those can change between a sweep and its resume.
  std::string hash() const;
};

// "run-0000" .. : the index zero-padded to 4 digits, more when the sweep has more than 10^4 runs.
std::string sweep_run_id(std::size_t index, std::size_t run_count);

// Reads, validates and expands a sweep file. The run count is computed before anything is expanded; above
// max_runs it is a ConfigError (saying the count, the limit and --force) unless `force`. Throws ConfigError
// listing every problem found, including those of the base pipeline.
SweepConfig load_sweep(const std::filesystem::path& file, bool force = false);

// The run's pipeline: load_pipeline(sweep.pipeline, run.overrides(sweep)).
PipelineConfig load_run_config(const SweepConfig& sweep, const SweepRun& run);

}  // namespace ivorybill::pipeline
