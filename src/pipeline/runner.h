// Planning and running a pipeline: the memory plan from the input's header alone, then the stages in
// order inside a locked run directory, each with its content hash, timing and metrics, the QA report,
// and the manifest written last.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "pipeline/pipeline_config.h"

namespace ivorybill::pipeline {

struct StagePlan {
  std::string name;
  std::string options_hash;  // sha256 of the stage name, version and resolved options
  MemoryEstimate memory;
};

struct RunPlan {
  std::vector<StagePlan> stages;
  std::optional<io::VolumeHeader> header;
  std::uint64_t peak_bytes = 0;       // estimated peak of the whole run
  std::uint64_t available_bytes = 0;  // memory available now
  std::string text(const PipelineConfig& config) const;  // what `ivorybill plan` prints
};

// Reads only headers. Throws what the header readers throw.
RunPlan plan_pipeline(const PipelineConfig& config);

struct RunOptions {
  std::filesystem::path out;  // the run directory
  bool force = false;         // run beyond the memory estimate; replace a finished run of another config
  std::string command_line;   // recorded in the lock and the manifest
  // Memory to plan against instead of what the machine reports (0: the machine's); for tests and for
  // schedulers that grant less than the node has.
  std::uint64_t available_bytes_override = 0;
};

struct RunOutcome {
  std::filesystem::path run_dir;
  nlohmann::json manifest;
};

// Throws ConfigError/ResourceError before any work, and the stage's error if a stage fails (after writing
// a manifest with status "failed" that says why).
RunOutcome run_pipeline(const PipelineConfig& config, const RunOptions& options, const ProgressCallback& progress = {});

// Library versions recorded in every manifest.
nlohmann::json library_versions();

}  // namespace ivorybill::pipeline
