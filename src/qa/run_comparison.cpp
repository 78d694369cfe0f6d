#include "qa/run_comparison.h"

#include <algorithm>
#include <cstdlib>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "qa/chart.h"
#include "qa/image_difference.h"
#include "qa/run_report.h"

namespace ivorybill::qa {
namespace {

struct Run {
  std::filesystem::path dir;
  nlohmann::json manifest, metrics, images;
};

Run read_run(const std::filesystem::path& dir) {
  Run r{dir, nullptr, nullptr, nlohmann::json::array()};
  if (!std::filesystem::exists(dir / "manifest.json"))
    throw IOError(fmt::format("{} has no manifest.json: it is not a finished run directory", dir.string()));
  r.manifest = nlohmann::json::parse(read_file(dir / "manifest.json"));
  if (std::filesystem::exists(dir / "metrics.json")) r.metrics = nlohmann::json::parse(read_file(dir / "metrics.json"));
  if (std::filesystem::exists(dir / "report/images.json"))
    r.images = nlohmann::json::parse(read_file(dir / "report/images.json"));
  return r;
}

std::map<std::string, std::string> rows_of(const nlohmann::json& j) {
  std::vector<std::pair<std::string, std::string>> rows;
  if (!j.is_null()) flatten_json(j, "", rows);
  return {rows.begin(), rows.end()};
}

// "B − A (x%)" for two numbers, "" otherwise.
std::string difference_text(const std::string& a, const std::string& b) {
  char* end_a = nullptr;
  char* end_b = nullptr;
  const double x = std::strtod(a.c_str(), &end_a), y = std::strtod(b.c_str(), &end_b);
  if (a.empty() || b.empty() || *end_a || *end_b || a == b) return "";
  return x != 0 ? fmt::format("{:+.4g} ({:+.2f}%)", y - x, 100 * (y - x) / std::abs(x)) : fmt::format("{:+.4g}", y - x);
}

// The resolved config with its stage list keyed by stage name, so each option is its own row.
nlohmann::json config_by_stage(const nlohmann::json& manifest) {
  nlohmann::json c = manifest.value("config", nlohmann::json::object());
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& s : c.value("stages", nlohmann::json::array())) stages[s.value("stage", "?")] = s.value("options", nlohmann::json());
  c["stages"] = stages;
  return c;
}

// Both runs' stages in one chart: A's stages in order, then any only B has; a stage one run lacks has no bar.
BarChart stage_comparison_chart(const Run& a, const Run& b) {
  BarChart c;
  c.title = "Stages: A and B";
  auto stages_of = [](const Run& r) { return r.manifest.value("stages", nlohmann::json::array()); };
  for (const Run* r : {&a, &b})
    for (const auto& s : stages_of(*r)) {
      const std::string name = s.value("name", "?");
      if (std::find(c.labels.begin(), c.labels.end(), name) == c.labels.end()) c.labels.push_back(name);
    }
  if (c.labels.empty()) return c;
  BarMeasure seconds, rss;
  seconds.axis_title = "time (s)", seconds.value_unit = " s";
  rss.axis_title = "peak RSS so far (MB)", rss.value_unit = " MB", rss.value_format = "{:.0f}";
  for (const auto& [run, name] : {std::pair{&a, "A"}, std::pair{&b, "B"}}) {
    BarSeries t{name, {}}, m{name, {}};
    for (const auto& label : c.labels) {
      std::optional<double> sec, mb;
      for (const auto& s : stages_of(*run))
        if (s.value("name", "?") == label) {
          if (s.contains("seconds") && s["seconds"].is_number()) sec = s["seconds"].get<double>();
          if (s.contains("peak_rss_bytes") && s["peak_rss_bytes"].is_number()) mb = s["peak_rss_bytes"].get<double>() / 1e6;
        }
      t.values.push_back(sec);
      m.values.push_back(mb);
    }
    seconds.series.push_back(t);
    rss.series.push_back(m);
  }
  c.measures = {seconds, rss};
  return c;
}

std::string label(const Run& r) {
  return fmt::format("{} ({})", r.dir.filename().string(), r.manifest.value("started_utc", ""));
}

}  // namespace

RunComparisonResult write_run_comparison(const std::filesystem::path& run_a, const std::filesystem::path& run_b,
                                         const std::filesystem::path& out) {
  const Run a = read_run(run_a), b = read_run(run_b);
  std::filesystem::create_directories(out / "a");
  std::filesystem::create_directories(out / "b");
  RunComparisonResult result;
  result.page = out / "index.html";

  std::string html = fmt::format(
      "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>ivorybill — comparison</title>\n<style>"
      "body{{font-family:sans-serif;max-width:1400px;margin:2em auto;color:#222}}table{{border-collapse:collapse}}"
      "td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left;font-size:13px}}th{{background:#eee}}"
      ".diff{{background:#fff3cd}}.trio{{display:grid;grid-template-columns:1fr 1fr 1fr;gap:.5em;margin-bottom:1.5em}}"
      ".trio img{{width:100%;border:1px solid #ddd}}figcaption{{font-size:13px;color:#444}}</style></head><body>\n"
      "<h1>ivorybill — two runs side by side</h1>\n<table><tr><th></th><th>A</th><th>B</th></tr>"
      "<tr><th>run</th><td>{}</td><td>{}</td></tr><tr><th>input</th><td>{}</td><td>{}</td></tr>"
      "<tr><th>config hash</th><td>{}</td><td>{}</td></tr></table>\n",
      html_escape(label(a)), html_escape(label(b)), html_escape(a.manifest["input"].value("path", "")),
      html_escape(b.manifest["input"].value("path", "")), a.manifest.value("config_hash", "").substr(0, 16),
      b.manifest.value("config_hash", "").substr(0, 16));

  // Configuration: only what differs.
  const auto ca = rows_of(config_by_stage(a.manifest)), cb = rows_of(config_by_stage(b.manifest));
  std::map<std::string, std::pair<std::string, std::string>> config_diff;
  for (const auto& [k, v] : ca)
    if (!cb.count(k) || cb.at(k) != v) config_diff[k] = {v, cb.count(k) ? cb.at(k) : "—"};
  for (const auto& [k, v] : cb)
    if (!ca.count(k)) config_diff[k] = {"—", v};
  result.differing_config_keys = static_cast<int>(config_diff.size());
  html += "<h2>Configuration differences</h2>\n";
  if (config_diff.empty()) html += "<p>The two runs have the same configuration.</p>\n";
  else {
    html += "<table><tr><th>key</th><th>A</th><th>B</th></tr>\n";
    for (const auto& [k, v] : config_diff)
      html += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td></tr>\n", html_escape(k), html_escape(v.first), html_escape(v.second));
    html += "</table>\n";
  }

  // Where each run spent its time and memory, stage by stage.
  if (const BarChart stages = stage_comparison_chart(a, b); !stages.labels.empty()) {
    const ChartScene scene = bar_chart_scene(stages);
    write_png(scene_image(scene), out / "stages.png");
    write_file_atomic(out / "stages.svg", scene_svg(scene));
    html += "<h2>Stages</h2>\n<figure class='chart' id='chart-stages'>\n" + scene_svg(scene) +
            "<figcaption>Time and peak RSS per stage, A and B — <a href='stages.png'>stages.png</a> · "
            "<a href='stages.svg'>stages.svg</a></figcaption></figure>\n";
  }

  // Pictures both reports have: A | B | yellow-scale difference.
  std::map<std::string, std::string> in_b;
  for (const auto& i : b.images)
    if (i.value("missing", "").empty()) in_b[i.value("file", "")] = i.value("caption", "");
  html += "<h2>Pictures</h2>\n";
  for (const auto& i : a.images) {
    const std::string file = i.value("file", "");
    if (!i.value("missing", "").empty() || !in_b.count(file)) continue;
    const auto pa = a.dir / "report" / file, pb = b.dir / "report" / file;
    if (!std::filesystem::exists(pa) || !std::filesystem::exists(pb)) continue;
    std::filesystem::copy_file(pa, out / "a" / file, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(pb, out / "b" / file, std::filesystem::copy_options::overwrite_existing);
    std::string diff_cell;
    try {
      const ImageDifference d = write_difference_png(pa, pb, out / ("difference_" + file), 8);
      diff_cell = fmt::format("<figure><img src='difference_{0}' alt='difference'><figcaption>difference: {1:.2f}% of "
                              "pixels differ by more than 8 levels, mean {2:.2f}, max {3:.0f}</figcaption></figure>",
                              html_escape(file), 100 * d.fraction_differing, d.mean_abs, d.max_abs);
    } catch (const InvalidInputError& e) {
      diff_cell = fmt::format("<figure><figcaption>no difference image: {}</figcaption></figure>", html_escape(e.what()));
    }
    html += fmt::format("<div class='trio'><figure><img src='a/{0}' alt='A'><figcaption>A: {1}</figcaption></figure>"
                        "<figure><img src='b/{0}' alt='B'><figcaption>B</figcaption></figure>{2}</div>\n",
                        html_escape(file), html_escape(i.value("caption", "")), diff_cell);
    ++result.compared_images;
  }
  if (result.compared_images == 0) html += "<p>The two reports share no pictures.</p>\n";

  // Every metric of both runs.
  const auto ma = rows_of(a.metrics), mb = rows_of(b.metrics);
  std::map<std::string, std::pair<std::string, std::string>> metrics;
  for (const auto& [k, v] : ma) metrics[k] = {v, mb.count(k) ? mb.at(k) : "—"};
  for (const auto& [k, v] : mb)
    if (!ma.count(k)) metrics[k] = {"—", v};
  html += "<h2>Metrics</h2><table><tr><th>metric</th><th>A</th><th>B</th><th>B − A</th></tr>\n";
  for (const auto& [k, v] : metrics) {
    const std::string d = difference_text(v.first, v.second);
    html += fmt::format("<tr{}><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", v.first != v.second ? " class='diff'" : "",
                        html_escape(k), html_escape(v.first), html_escape(v.second), html_escape(d));
  }
  html += "</table>\n</body></html>\n";
  write_file_atomic(result.page, html);
  return result;
}

}  // namespace ivorybill::qa
