// The QA report of a run: report/index.html with the pictures beside it in report/ (PNG files named
// relative to the page), the HU histogram inline as SVG, the metrics table and the resolved configuration.
// No scripts, no network: the folder opens offline in any browser and can be archived with the run.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "qa/chart.h"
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
  bool chart_files = false;  // report/<stem>.png and .svg of each report_charts() entry exist: link them
};

// A chart of the report, drawn inline as SVG and written as report/<stem>.png and report/<stem>.svg.
struct ReportChart {
  std::string stem;     // file name without extension: "stages", "surface_distances"
  std::string section;  // the page section it belongs to: "stages" or "surfaces"
  std::string caption;
  BarChart chart;
};

// The charts that the manifest and metrics support, in page order:
//  - "stages": seconds and peak RSS per stage (manifest "stages"; peak RSS is the process's peak so far);
//  - "surface_sizes": triangles and vertices per surface (metrics surface_metrics);
//  - "surface_distances": mean and 95th-percentile distance to the truth in voxels, with the accuracy
//    targets (when surface_metrics has a truth);
//  - "surface_volume_errors": enclosed volume against the truth's, percent, with the ±1 % target.
// `metrics` may be null.
std::vector<ReportChart> report_charts(const nlohmann::json& manifest, const nlohmann::json* metrics);

// Writes report_dir/<stem>.png and .svg of each chart (atomic writes); returns the file names written,
// relative to report_dir. Throws IOError.
std::vector<std::string> write_report_charts(const std::vector<ReportChart>& charts,
                                             const std::filesystem::path& report_dir);

// The page as HTML text. Incomplete when an image is marked incomplete or a reason is given: a banner
// at the top says so and why.
std::string render_run_report(const RunReportInput& input);

std::string html_escape(const std::string& text);

// Nested JSON as table rows "a.b.c" -> value text; arrays longer than 12 become "[N values]".
void flatten_json(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& rows);

}  // namespace ivorybill::qa
