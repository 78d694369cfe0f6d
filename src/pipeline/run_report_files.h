// The QA report is built from the run directory's files alone (manifest, metrics.json,
// config.resolved.yaml, the histogram CSV, report/images.json), so `ivorybill report RUN_DIR` rebuilds
// exactly the page the run wrote, and a report can never show numbers the run directory does not hold.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ivorybill::pipeline {

// The report page for run directory `dir`; `manifest` is the manifest as written (or about to be).
// Writes the page's charts beside it first (report/stages.png and .svg, report/surface_*.png and .svg,
// see qa::report_charts) and, when `written` is given, appends their paths relative to `dir`
// ("report/stages.png") so the caller can record them as outputs.
std::string render_report_from_run_dir(const std::filesystem::path& dir, const nlohmann::json& manifest,
                                       std::vector<std::string>* written = nullptr);

// Rebuilds dir/report/index.html and its charts and updates their sha256 and size in the manifest (both written
// atomically). Throws IOError when the directory is in use by a run or has no valid manifest.
void rebuild_report(const std::filesystem::path& dir);

}  // namespace ivorybill::pipeline
