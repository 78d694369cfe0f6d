#include "qa/histogram_plot.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "qa/raster_canvas.h"

namespace ivorybill::qa {
namespace {

struct Marker {
  int hu;
  const char* label;
};
// Nominal HU (Hounsfield 1973, Br J Radiol 46:1016; thesis ch. 4), listed in docs/references.md.
constexpr Marker kMarkers[] = {
    {-1000, "air"}, {0, "water"}, {60, "soft tissue"}, {1000, "bone"}, {3071, "top of range"}};

// Maps HU and counts to chart pixels; shared by the SVG and PNG so both show the same thing.
struct ChartScale {
  double left, top, plot_w, plot_h;
  double lo, hi;
  double log_peak;
  std::int64_t peak;
  double x_of(double hu) const { return left + plot_w * (hu - lo) / std::max(1.0, hi - lo); }
  double y_of(double count) const { return top + plot_h * (1.0 - std::log10(count + 1.0) / log_peak); }
};

ChartScale make_scale(const HistogramSeries& h, double left, double top, double plot_w, double plot_h) {
  ChartScale s{
      left, top, plot_w, plot_h, double(h.first_hu), double(h.first_hu) + double(h.counts.size()) * h.bin_width_hu,
      1.0,  1};
  for (auto c : h.counts) s.peak = std::max(s.peak, c);
  s.log_peak = std::log10(static_cast<double>(s.peak) + 1.0);
  return s;
}

// HU tick step giving about 6-12 ticks over the range.
int tick_step(double range) {
  for (int step : {50, 100, 200, 250, 500, 1000, 2000, 5000})
    if (range / step <= 12) return step;
  return 10000;
}

std::string svg_colour(const glm::dvec3& c) {
  Rgb8 q = to_rgb8(c);
  return fmt::format("#{:02x}{:02x}{:02x}", q.r, q.g, q.b);
}

}  // namespace

std::string HistogramPlotOptions::validate() const {
  if (width < 200 || width > 8192 || height < 120 || height > 8192)
    return fmt::format("size {}x{} px is outside [200..8192] x [120..8192]", width, height);
  return {};
}

std::string histogram_svg(const HistogramSeries& h, int width, int height) {
  HistogramMarks nominal_only;
  return histogram_svg(h, nominal_only, width, height);
}

std::string histogram_svg(const HistogramSeries& h, const HistogramMarks& marks, int width, int height) {
  const int left = 60, right = 12, top = 12, bottom = 40;
  const ChartScale s = make_scale(h, left, top, width - left - right, height - top - bottom);

  std::string svg = fmt::format(
      "<svg xmlns='http://www.w3.org/2000/svg' width='{}' height='{}' viewBox='0 0 {} {}' font-family='sans-serif' "
      "font-size='11'>\n<rect x='{}' y='{}' width='{}' height='{}' fill='#fafafa' stroke='#999'/>\n",
      width, height, width, height, left, top, s.plot_w, s.plot_h);
  if (marks.window) {
    // Clipped to the plot so a wide window does not paint the axes.
    double x0 = std::clamp(s.x_of(marks.window->level_hu - marks.window->width_hu / 2), s.left, s.left + s.plot_w);
    double x1 = std::clamp(s.x_of(marks.window->level_hu + marks.window->width_hu / 2), s.left, s.left + s.plot_w);
    svg += fmt::format(
        "<rect x='{:.1f}' y='{}' width='{:.1f}' height='{}' fill='#f2c94c' fill-opacity='0.25'/>"
        "<text x='{:.1f}' y='{}' fill='#8a6d00'>window L {:g} W {:g}</text>\n",
        x0, top, x1 - x0, s.plot_h, x0 + 3, top + s.plot_h - 6, marks.window->level_hu, marks.window->width_hu);
  }
  std::string path = fmt::format("M{:.1f},{:.1f}", s.x_of(s.lo), s.y_of(0));
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    double x0 = s.x_of(s.lo + static_cast<double>(b) * h.bin_width_hu),
           x1 = s.x_of(s.lo + static_cast<double>(b + 1) * h.bin_width_hu);
    double y = s.y_of(static_cast<double>(h.counts[b]));
    path += fmt::format(" L{:.1f},{:.1f} L{:.1f},{:.1f}", x0, y, x1, y);
  }
  path += fmt::format(" L{:.1f},{:.1f} Z", s.x_of(s.hi), s.y_of(0));
  svg += fmt::format("<path d='{}' fill='#4a7ab5' fill-opacity='0.6' stroke='#23466e' stroke-width='0.8'/>\n", path);
  if (marks.nominal_tissues)
    for (const auto& m : kMarkers) {
      if (m.hu < s.lo || m.hu > s.hi) continue;
      double x = s.x_of(m.hu);
      svg += fmt::format(
          "<line x1='{0:.1f}' y1='{1}' x2='{0:.1f}' y2='{2}' stroke='#c0392b' stroke-dasharray='3,3'/>"
          "<text x='{3:.1f}' y='{4}' fill='#c0392b'>{5} ({6})</text>\n",
          x, top, top + s.plot_h, x + 3, top + 12, m.label, m.hu);
    }
  for (std::size_t i = 0; i < marks.thresholds.size(); ++i) {
    const auto& t = marks.thresholds[i];
    if (t.hu < s.lo || t.hu > s.hi) continue;
    double x = s.x_of(t.hu);
    std::string c = svg_colour(t.rgb);
    svg += fmt::format(
        "<line class='threshold' x1='{0:.1f}' y1='{1}' x2='{0:.1f}' y2='{2}' stroke='{3}' stroke-width='2'/>"
        "<text x='{4:.1f}' y='{5}' fill='{3}' font-weight='bold'>{6} {7:g} HU</text>\n",
        x, top, top + s.plot_h, c, x + 4, top + 28 + 14 * static_cast<int>(i), t.label, t.hu);
  }
  const int step = 500;  // the original chart's ticks; the PNG adapts its step
  for (int t = static_cast<int>(std::ceil(s.lo / step)) * step; t <= s.hi; t += step)
    svg += fmt::format("<text x='{:.1f}' y='{}' text-anchor='middle'>{}</text>\n", s.x_of(t), top + s.plot_h + 14, t);
  svg += fmt::format("<text x='{:.1f}' y='{}' text-anchor='middle'>Hounsfield units (bin {} HU)</text>\n",
                     left + s.plot_w / 2, height - 6, h.bin_width_hu);
  for (int e = 0; std::pow(10.0, e) <= s.peak; ++e)
    svg += fmt::format("<text x='{}' y='{:.1f}' text-anchor='end'>1e{}</text>\n", left - 4,
                       s.y_of(std::pow(10.0, e)) + 4, e);
  svg += fmt::format("<text transform='translate(14,{:.1f}) rotate(-90)' text-anchor='middle'>voxels (log)</text>\n",
                     top + s.plot_h / 2);
  svg += "</svg>\n";
  return svg;
}

void write_histogram_png(const HistogramSeries& h, const HistogramMarks& marks, const std::filesystem::path& png,
                         const HistogramPlotOptions& options) {
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("histogram plot options: " + why);
  if (h.counts.empty() || h.bin_width_hu <= 0)
    throw InvalidInputError(
        fmt::format("histogram {}: no bins (bin width {} HU)", png.filename().string(), h.bin_width_hu));
  const Rgb8 paper{255, 255, 255}, ink{34, 34, 34}, grid{225, 225, 225}, fill{74, 122, 181}, edge{35, 70, 110},
      nominal{192, 57, 43};
  RgbImage im(options.width, options.height, paper);
  const int title_h = options.title.empty() ? 0 : 24;
  const int left = 70, right = 16, top = 22 + title_h, bottom = 48;
  const ChartScale s = make_scale(h, left, top, options.width - left - right, options.height - top - bottom);
  const int px0 = left, px1 = left + static_cast<int>(s.plot_w), py0 = top, py1 = top + static_cast<int>(s.plot_h);
  if (!options.title.empty()) draw_text(im, left, 6, options.title, TextStyle{.font_px = 15, .bold = true});
  fill_rect(im, px0, py0, px1, py1, Rgb8{250, 250, 250});

  for (int e = 0; std::pow(10.0, e) <= s.peak; ++e) {
    int y = static_cast<int>(std::lround(s.y_of(std::pow(10.0, e))));
    draw_line(im, px0, y, px1 - 1, y, grid);
    draw_text(im, left - 6, y - 7, fmt::format("1e{}", e), TextStyle{.font_px = 12, .align = TextStyle::Align::right});
  }
  if (marks.window) {
    int x0 = static_cast<int>(std::lround(
        std::clamp(s.x_of(marks.window->level_hu - marks.window->width_hu / 2), s.left, s.left + s.plot_w)));
    int x1 = static_cast<int>(std::lround(
        std::clamp(s.x_of(marks.window->level_hu + marks.window->width_hu / 2), s.left, s.left + s.plot_w)));
    blend_rect(im, x0, py0, x1, py1, Rgb8{242, 201, 76}, 0.35);
    // Above the plot, right-aligned, where no bar or mark can cover it.
    const std::string text =
        fmt::format("display window L {:g} W {:g} HU (shaded)", marks.window->level_hu, marks.window->width_hu);
    const int tx = px1, ty = std::max(2, py0 - 18);
    TextStyle style{.font_px = 12, .colour = Rgb8{138, 109, 0}, .align = TextStyle::Align::right};
    TextBox box = measure_text(text, style);
    blend_rect(im, tx - box.width - 22, ty + 2, tx - box.width - 8, ty + 12, Rgb8{242, 201, 76}, 0.6);
    draw_text(im, tx, ty, text, style);
  }
  // Bars: one column per output pixel takes the largest bin it covers, so narrow peaks survive.
  for (int x = px0; x < px1; ++x) {
    double hu0 = s.lo + (x - s.left) / s.plot_w * (s.hi - s.lo),
           hu1 = s.lo + (x + 1 - s.left) / s.plot_w * (s.hi - s.lo);
    auto b0 = static_cast<std::ptrdiff_t>(std::floor((hu0 - s.lo) / h.bin_width_hu));
    auto b1 = static_cast<std::ptrdiff_t>(std::ceil((hu1 - s.lo) / h.bin_width_hu));
    b0 = std::clamp<std::ptrdiff_t>(b0, 0, static_cast<std::ptrdiff_t>(h.counts.size()) - 1);
    b1 = std::clamp<std::ptrdiff_t>(b1, b0 + 1, static_cast<std::ptrdiff_t>(h.counts.size()));
    std::int64_t c = 0;
    for (auto b = b0; b < b1; ++b) c = std::max(c, h.counts[static_cast<std::size_t>(b)]);
    if (c <= 0) continue;
    int y = static_cast<int>(std::lround(s.y_of(static_cast<double>(c))));
    blend_rect(im, x, y, x + 1, py1, fill, 0.65);
    im.set(x, std::clamp(y, py0, py1 - 1), edge);
  }
  if (marks.nominal_tissues) {
    // Labels of close marks (water 0, soft tissue 60) would overlap: a label that would hit the previous
    // one in its row drops to the next row.
    int row_end[3] = {-1 << 20, -1 << 20, -1 << 20};
    for (const auto& m : kMarkers) {
      if (m.hu < s.lo || m.hu > s.hi) continue;
      int x = static_cast<int>(std::lround(s.x_of(m.hu)));
      for (int y = py0; y < py1; y += 6) draw_line(im, x, y, x, std::min(y + 2, py1 - 1), nominal);
      const std::string label = fmt::format("{} ({})", m.label, m.hu);
      const TextStyle style{.font_px = 11, .colour = nominal};
      const int width = measure_text(label, style).width;
      int row = 0;
      while (row < 2 && x + 3 <= row_end[row] + 4) ++row;
      draw_text(im, x + 3, py0 + 3 + 13 * row, label, style);
      row_end[row] = x + 3 + width;
    }
  }
  for (std::size_t i = 0; i < marks.thresholds.size(); ++i) {
    const auto& t = marks.thresholds[i];
    if (t.hu < s.lo || t.hu > s.hi) continue;
    int x = static_cast<int>(std::lround(s.x_of(t.hu)));
    Rgb8 c = to_rgb8(t.rgb);
    draw_line(im, x, py0, x, py1 - 1, c, 2);
    draw_text(im, x + 5, py0 + 44 + 16 * static_cast<int>(i), fmt::format("{} {:g} HU", t.label, t.hu),
              TextStyle{.font_px = 12, .colour = c, .bold = true});
  }
  draw_frame(im, px0 - 1, py0 - 1, px1 + 1, py1 + 1, Rgb8{153, 153, 153});
  const int step = tick_step(s.hi - s.lo);
  for (int t = static_cast<int>(std::ceil(s.lo / step)) * step; t <= s.hi; t += step) {
    int x = static_cast<int>(std::lround(s.x_of(t)));
    draw_line(im, x, py1, x, py1 + 4, ink);
    draw_text(im, x, py1 + 7, std::to_string(t), TextStyle{.font_px = 12, .align = TextStyle::Align::center});
  }
  draw_text(im, left + static_cast<int>(s.plot_w / 2), options.height - 20,
            fmt::format("Hounsfield units (bin {} HU)", h.bin_width_hu),
            TextStyle{.font_px = 13, .align = TextStyle::Align::center});
  TextStyle vertical{.font_px = 13, .rotation_deg = 90};
  TextBox vb = measure_text("voxels (log)", vertical);
  draw_text(im, 8, top + static_cast<int>(s.plot_h / 2) - vb.height / 2, "voxels (log)", vertical);
  write_png(im, png);
}

}  // namespace ivorybill::qa
