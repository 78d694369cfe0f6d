#include "qa/run_report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace ivorybill::qa {
namespace {

struct Marker {
  int hu;
  const char* label;
};
// Nominal HU of REFERENCE_VALUES.md (thesis ch. 4).
constexpr Marker kMarkers[] = {{-1000, "air"}, {0, "water"}, {60, "soft tissue"}, {1000, "bone"}, {3071, "top of range"}};

std::string value_text(const nlohmann::json& v) {
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

// Flattens nested metrics into rows "a.b.c" -> value, skipping bulky arrays.
void flatten(const nlohmann::json& j, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& rows) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), rows);
  } else if (j.is_array() && j.size() > 12) {
    rows.emplace_back(prefix, fmt::format("[{} values]", j.size()));
  } else {
    rows.emplace_back(prefix, value_text(j));
  }
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string histogram_svg(const HistogramSeries& h, int width, int height) {
  const int left = 60, right = 12, top = 12, bottom = 40;
  const double plot_w = width - left - right, plot_h = height - top - bottom;
  const int lo = h.first_hu, hi = h.first_hu + static_cast<int>(h.counts.size()) * h.bin_width_hu;
  std::int64_t peak = 1;
  for (auto c : h.counts) peak = std::max(peak, c);
  const double log_peak = std::log10(static_cast<double>(peak) + 1.0);
  auto x_of = [&](double hu) { return left + plot_w * (hu - lo) / std::max(1, hi - lo); };
  auto y_of = [&](double count) { return top + plot_h * (1.0 - std::log10(count + 1.0) / log_peak); };

  std::string svg = fmt::format(
      "<svg xmlns='http://www.w3.org/2000/svg' width='{}' height='{}' viewBox='0 0 {} {}' font-family='sans-serif' "
      "font-size='11'>\n<rect x='{}' y='{}' width='{}' height='{}' fill='#fafafa' stroke='#999'/>\n",
      width, height, width, height, left, top, plot_w, plot_h);
  std::string path = fmt::format("M{:.1f},{:.1f}", x_of(lo), y_of(0));
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    double x0 = x_of(lo + static_cast<double>(b) * h.bin_width_hu), x1 = x_of(lo + static_cast<double>(b + 1) * h.bin_width_hu);
    double y = y_of(static_cast<double>(h.counts[b]));
    path += fmt::format(" L{:.1f},{:.1f} L{:.1f},{:.1f}", x0, y, x1, y);
  }
  path += fmt::format(" L{:.1f},{:.1f} Z", x_of(hi), y_of(0));
  svg += fmt::format("<path d='{}' fill='#4a7ab5' fill-opacity='0.6' stroke='#23466e' stroke-width='0.8'/>\n", path);
  for (const auto& m : kMarkers) {
    if (m.hu < lo || m.hu > hi) continue;
    double x = x_of(m.hu);
    svg += fmt::format("<line x1='{0:.1f}' y1='{1}' x2='{0:.1f}' y2='{2}' stroke='#c0392b' stroke-dasharray='3,3'/>"
                       "<text x='{3:.1f}' y='{4}' fill='#c0392b'>{5} ({6})</text>\n",
                       x, top, top + plot_h, x + 3, top + 12, m.label, m.hu);
  }
  // HU axis ticks every 500 HU.
  for (int t = static_cast<int>(std::ceil(lo / 500.0)) * 500; t <= hi; t += 500)
    svg += fmt::format("<text x='{:.1f}' y='{}' text-anchor='middle'>{}</text>\n", x_of(t), top + plot_h + 14, t);
  svg += fmt::format("<text x='{:.1f}' y='{}' text-anchor='middle'>Hounsfield units (bin {} HU)</text>\n", left + plot_w / 2,
                     height - 6, h.bin_width_hu);
  for (int e = 0; std::pow(10.0, e) <= peak; ++e)
    svg += fmt::format("<text x='{}' y='{:.1f}' text-anchor='end'>1e{}</text>\n", left - 4, y_of(std::pow(10.0, e)) + 4, e);
  svg += fmt::format("<text transform='translate(14,{:.1f}) rotate(-90)' text-anchor='middle'>voxels (log)</text>\n",
                     top + plot_h / 2);
  svg += "</svg>\n";
  return svg;
}

std::string render_run_report(const RunReportInput& in) {
  const nlohmann::json& m = *in.manifest;
  std::string title = fmt::format("ivorybill — {}", m["pipeline"].value("name", "run"));
  std::string html = fmt::format(
      "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>{}</title>\n<style>"
      "body{{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}}"
      "table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left;font-size:13px}}"
      "th{{background:#eee}}pre{{background:#f4f4f4;padding:1em;overflow:auto;font-size:12px}}"
      ".warn{{color:#a04000}}</style></head><body>\n<h1>{}</h1>\n",
      html_escape(title), html_escape(title));

  html += "<h2>Run</h2><table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    html += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", html_escape(k), html_escape(v));
  };
  row("input", m.contains("input") ? m["input"].value("path", "") : "");
  row("started (UTC)", m.value("started_utc", ""));
  row("config hash", m.value("config_hash", ""));
  row("host", m.value("host", ""));
  row("ivorybill", m["versions"].value("ivorybill", ""));
  html += "</table>\n";

  if (m.contains("stages")) {
    html += "<h2>Stages</h2><table><tr><th>stage</th><th>seconds</th><th>peak RSS</th><th>hash</th></tr>\n";
    for (const auto& s : m["stages"])
      html += fmt::format("<tr><td>{}</td><td>{:.3f}</td><td>{:.1f} MB</td><td><code>{}</code></td></tr>\n",
                          html_escape(s.value("name", "")), s.value("seconds", 0.0), s.value("peak_rss_bytes", 0.0) / 1e6,
                          s.value("hash", "").substr(0, 16));
    html += "</table>\n";
  }

  if (in.histogram) {
    html += "<h2>HU histogram</h2>\n" + histogram_svg(*in.histogram);
  }

  if (m.contains("warnings") && !m["warnings"].empty()) {
    html += "<h2>Warnings</h2><ul>\n";
    for (const auto& w : m["warnings"]) html += fmt::format("<li class='warn'>{}</li>\n", html_escape(w.get<std::string>()));
    html += "</ul>\n";
  }

  if (in.metrics) {
    html += "<h2>Metrics</h2><table><tr><th>metric</th><th>value</th></tr>\n";
    std::vector<std::pair<std::string, std::string>> rows;
    flatten(*in.metrics, "", rows);
    for (const auto& [k, v] : rows) html += fmt::format("<tr><td>{}</td><td>{}</td></tr>\n", html_escape(k), html_escape(v));
    html += "</table>\n";
  }

  html += "<h2>Resolved configuration</h2><pre>" + html_escape(in.resolved_yaml) + "</pre>\n";
  html += "</body></html>\n";
  return html;
}

}  // namespace ivorybill::qa
