#include "qa/run_report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace ivorybill::qa {
namespace {

std::string value_text(const nlohmann::json& v) {
  if (v.is_number_float()) return fmt::format("{:.6g}", v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

// Flattens nested metrics into rows "a.b.c" -> value, skipping bulky arrays.
void flatten(const nlohmann::json& j, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& rows) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), rows);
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
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;  // attributes here are single-quoted
      default:
        out += c;
    }
  }
  return out;
}

std::string render_run_report(const RunReportInput& in) {
  const nlohmann::json& m = *in.manifest;
  std::string title = fmt::format("ivorybill — {}", m["pipeline"].value("name", "run"));
  std::string html = fmt::format(
      "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>{}</title>\n<style>"
      "body{{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}}"
      "table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left;font-size:13px}}"
      "th{{background:#eee}}pre{{background:#f4f4f4;padding:1em;overflow:auto;font-size:12px}}"
      ".warn{{color:#a04000}}.incomplete{{background:#fff3cd;border:1px solid #e0b252;padding:.6em 1em}}"
      "figure{{display:inline-block;margin:0 1em 1em 0;vertical-align:top}}figure img{{max-width:100%;border:1px solid "
      "#ddd}}"
      "figcaption{{font-size:13px;color:#444}}"
      ".missing{{width:400px;height:120px;display:flex;align-items:center;justify-content:center;text-align:center;"
      "border:1px dashed #b55;color:#a33;background:#fbf3f3;font-size:14px;padding:0 1em}}"
      "</style></head><body>\n<h1>{}</h1>\n",
      html_escape(title), html_escape(title));

  std::vector<std::string> incomplete = in.incomplete_reasons;
  for (const auto& im : in.images)
    if (im.incomplete && !im.missing.empty()) incomplete.push_back(im.missing);
  std::sort(incomplete.begin(), incomplete.end());
  incomplete.erase(std::unique(incomplete.begin(), incomplete.end()), incomplete.end());
  if (!incomplete.empty()) {
    html += "<div class='incomplete' id='report-incomplete'><strong>Report incomplete.</strong><ul>\n";
    for (const auto& r : incomplete) html += fmt::format("<li>{}</li>\n", html_escape(r));
    html += "</ul></div>\n";
  }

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
                          html_escape(s.value("name", "")), s.value("seconds", 0.0),
                          s.value("peak_rss_bytes", 0.0) / 1e6, s.value("hash", "").substr(0, 16));
    html += "</table>\n";
  }

  if (!in.images.empty()) {
    html += "<h2>Pictures</h2>\n";
    for (const auto& im : in.images) {
      if (im.missing.empty() && !im.file.empty())
        html += fmt::format("<figure><img src='{}' alt='{}'><figcaption>{}</figcaption></figure>\n",
                            html_escape(im.file), html_escape(im.caption), html_escape(im.caption));
      else
        html +=
            fmt::format("<figure><div class='missing'>missing: {}</div><figcaption>{}</figcaption></figure>\n",
                        html_escape(im.missing.empty() ? "no picture was made" : im.missing), html_escape(im.caption));
    }
  }

  if (in.histogram) {
    html += "<h2>HU histogram</h2>\n" + histogram_svg(*in.histogram, in.histogram_marks);
  }

  if (m.contains("warnings") && !m["warnings"].empty()) {
    html += "<h2>Warnings</h2><ul>\n";
    for (const auto& w : m["warnings"])
      html += fmt::format("<li class='warn'>{}</li>\n", html_escape(w.get<std::string>()));
    html += "</ul>\n";
  }

  if (in.metrics) {
    html += "<h2>Metrics</h2><table><tr><th>metric</th><th>value</th></tr>\n";
    std::vector<std::pair<std::string, std::string>> rows;
    flatten(*in.metrics, "", rows);
    for (const auto& [k, v] : rows)
      html += fmt::format("<tr><td>{}</td><td>{}</td></tr>\n", html_escape(k), html_escape(v));
    html += "</table>\n";
  }

  html += "<h2>Resolved configuration</h2><pre>" + html_escape(in.resolved_yaml) + "</pre>\n";
  html += "</body></html>\n";
  return html;
}

}  // namespace ivorybill::qa
