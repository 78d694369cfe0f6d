// The HU histogram of a scan as a chart: log-scale voxel counts over Hounsfield units, the display window
// [level - width/2, level + width/2] shaded, the segmentation thresholds as labelled lines and the nominal
// tissue values (air, water, soft tissue, bone) as faint dashed marks. Two outputs with the same content:
// inline SVG for the HTML report and a PNG for side-by-side comparison of runs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::qa {

struct HistogramSeries {
  int first_hu = 0;      // lower edge of bin 0, HU
  int bin_width_hu = 1;  // HU
  std::vector<std::int64_t> counts;
};

struct HuWindow {
  double level_hu = 400;   // centre, HU
  double width_hu = 2000;  // full width, HU
};

struct HuThreshold {
  double hu = 0;
  std::string label;              // "skin", "bone"
  glm::dvec3 rgb{0.8, 0.2, 0.2};  // line colour, 0..1 (the same colour as the mask outline)
};

struct HistogramMarks {
  std::optional<HuWindow> window;
  std::vector<HuThreshold> thresholds;
  bool nominal_tissues = true;  // faint marks at air -1000, water 0, soft tissue 60, bone 1000 HU
};

struct HistogramPlotOptions {
  int width = 900, height = 360;  // pixels
  std::string title;              // drawn above the plot when not empty
  std::string validate() const;
};

// SVG markup (no scripts). The first form is the original chart (nominal marks only).
std::string histogram_svg(const HistogramSeries& histogram, int width_px = 760, int height_px = 300);
std::string histogram_svg(const HistogramSeries& histogram, const HistogramMarks& marks, int width_px = 760,
                          int height_px = 300);

// The same chart as a PNG (atomic write). Needs no display. Throws InvalidInputError for an empty series.
void write_histogram_png(const HistogramSeries& histogram, const HistogramMarks& marks,
                         const std::filesystem::path& png, const HistogramPlotOptions& options = {});

}  // namespace ivorybill::qa
