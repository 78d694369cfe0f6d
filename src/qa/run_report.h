// The QA report of a run: report/index.html, self-contained (inline SVG, no scripts, no network), so it
// opens offline in any browser and can be mailed or archived with the run.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ivorybill::qa {

struct HistogramSeries {
  int first_hu = 0;
  int bin_width_hu = 1;
  std::vector<std::int64_t> counts;
};

struct RunReportInput {
  const nlohmann::json* manifest = nullptr;  // the manifest as it will be written (status may still be "running")
  const nlohmann::json* metrics = nullptr;   // metrics.json
  std::string resolved_yaml;
  std::optional<HistogramSeries> histogram;
};

std::string render_run_report(const RunReportInput& input);

// The HU histogram as an SVG chart: log-scale voxel counts, the nominal tissue HU marked.
std::string histogram_svg(const HistogramSeries& histogram, int width_px = 760, int height_px = 300);

std::string html_escape(const std::string& text);

}  // namespace ivorybill::qa
