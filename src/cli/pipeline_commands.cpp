// ivorybill run | plan | validate PIPELINE.yaml [--input PATH] [--out DIR] [--set stage.key=value]...
#include <tbb/global_control.h>

#include <cstdio>
#include <memory>

#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/progress_display.h"
#include "pipeline/pipeline_config.h"
#include "pipeline/runner.h"
#include "pipeline/stage_cache.h"

namespace ivorybill::cli {
namespace {

struct PipelineFlags {
  std::string pipeline;
  std::string input;
  std::string truth;
  std::string out;
  std::vector<std::string> sets;
  int threads = 0;
  bool force = false;
  std::string cache;
  double cache_max_gb = 20;
};

void add_shared_flags(CLI::App* sub, PipelineFlags& f, bool with_run_flags) {
  sub->add_option("PIPELINE", f.pipeline, "pipeline file (YAML), e.g. pipelines/reconstruct.yaml")->required();
  sub->add_option("--input", f.input, "input volume (file, DICOM/TIFF folder or TIFF pattern); replaces the file's input");
  sub->add_option("--truth", f.truth, "ground truth (a phantom's truth.json) to measure against; default: truth.json beside the input");
  sub->add_option("--set", f.sets, "override an option: stage.key=value (YAML value), repeatable")->take_all();
  if (with_run_flags) {
    sub->add_option("--out", f.out, "run directory (default runs/<pipeline name>)");
    sub->add_option("--threads", f.threads, "worker threads (default: all cores)")->check(CLI::Range(1, 1024));
    sub->add_option("--cache", f.cache,
                    "stage cache folder: reuse the stages an earlier run with the same options and upstream computed, "
                    "and store this run's");
    sub->add_option("--cache-max-gb", f.cache_max_gb, "bound of the stage cache; least recently used entries go first")
        ->check(CLI::Range(0.001, 1e6));
    sub->add_flag("--force", f.force,
                  "run even when the memory estimate exceeds what is available, and replace a finished run of "
                  "another configuration in --out");
  }
}

pipeline::PipelineConfig load(const PipelineFlags& f) {
  pipeline::ConfigOverrides o;
  if (!f.input.empty()) o.input = f.input;
  if (!f.truth.empty()) o.truth = f.truth;
  o.sets = f.sets;
  return pipeline::load_pipeline(f.pipeline, o);
}

}  // namespace

Command add_pipeline_commands(CLI::App& app, const std::string& command_line) {
  auto flags = std::make_shared<PipelineFlags>();
  CLI::App* run = app.add_subcommand("run", "run a pipeline into a run directory (manifest.json is written last)");
  CLI::App* plan = app.add_subcommand("plan", "print the resolved config, the stages and the memory estimate; does no work");
  CLI::App* validate = app.add_subcommand("validate", "check a pipeline file strictly; exit 0 when valid");
  add_shared_flags(run, *flags, true);
  add_shared_flags(plan, *flags, false);
  add_shared_flags(validate, *flags, false);

  return [=, &app]() -> int {
    pipeline::PipelineConfig config = load(*flags);
    if (app.got_subcommand(validate)) {
      std::printf("%s: valid (%zu stages, input %s)\n", flags->pipeline.c_str(), config.stages.size(),
                  config.input.string().c_str());
      return 0;
    }
    if (app.got_subcommand(plan)) {
      std::fputs(pipeline::plan_pipeline(config).text(config).c_str(), stdout);
      return 0;
    }
    std::unique_ptr<tbb::global_control> threads;
    if (flags->threads > 0)
      threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, flags->threads);
    pipeline::RunOptions options;
    options.out = flags->out.empty() ? std::filesystem::path("runs") / config.name : std::filesystem::path(flags->out);
    options.force = flags->force;
    options.command_line = command_line;
    std::unique_ptr<pipeline::StageCache> cache;
    if (!flags->cache.empty()) {
      cache = std::make_unique<pipeline::StageCache>(flags->cache, static_cast<std::uint64_t>(flags->cache_max_gb * 1e9));
      options.cache = cache.get();
    }
    pipeline::RunOutcome outcome;
    {
      ProgressDisplay display;
      outcome = pipeline::run_pipeline(config, options, display.callback());
    }
    std::printf("run complete: %s\nreport:       %s\nmanifest:     %s\n", outcome.run_dir.string().c_str(),
                (outcome.run_dir / "report" / "index.html").string().c_str(),
                (outcome.run_dir / "manifest.json").string().c_str());
    return 0;
  };
}

}  // namespace ivorybill::cli
