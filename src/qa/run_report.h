// The QA report of a run: report/index.html with the pictures beside it in report/ (PNG files named
// relative to the page), the HU histogram inline as SVG, the metrics table and the resolved configuration.
// No scripts, no network: the folder opens offline in any browser and can be archived with the run.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "qa/histogram_plot.h"  // HistogramSeries, histogram_svg

namespace ivorybill::qa {

// One picture of the report. Either `file` (a PNG in report/, relative name such as "skin_dorsal.png")
// or `missing` (why there is no picture: "skin mesh is empty", "no X display: ..."), never a blank image.
struct ReportImage {
  std::string file;
  std::string caption;
  std::string missing;      // non-empty: the panel shows "missing: <this>" instead of an image
  bool incomplete = false;  // missing because of this machine (no display), not the data: marks the report incomplete
};

struct RunReportInput {
  const nlohmann::json* manifest = nullptr;  // the manifest as it will be written (status may still be "running")
  const nlohmann::json* metrics = nullptr;   // metrics.json
  std::string resolved_yaml;
  std::optional<HistogramSeries> histogram;
  HistogramMarks histogram_marks;               // window shaded and thresholds drawn on the histogram
  std::vector<ReportImage> images;              // in display order
  std::vector<std::string> incomplete_reasons;  // more reasons for an "incomplete" banner
};

// The page as HTML text. Incomplete when an image is marked incomplete or a reason is given: a banner
// at the top says so and why.
std::string render_run_report(const RunReportInput& input);

std::string html_escape(const std::string& text);

// Nested JSON as table rows "a.b.c" -> value text; arrays longer than 12 become "[N values]".
void flatten_json(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& rows);

}  // namespace ivorybill::qa
