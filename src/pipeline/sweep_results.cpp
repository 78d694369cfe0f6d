#include "pipeline/sweep_results.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text.h"
#include "io/mesh_writer.h"
#include "qa/chart.h"
#include "qa/headless_display.h"
#include "qa/mesh_render.h"
#include "qa/run_report.h"

namespace ivorybill::pipeline {
namespace {

namespace fs = std::filesystem;

std::string number_cell(double v) { return fmt::format("{}", v); }

// A parameter as people read it: a quoted YAML string without its quotes ("\"/data/ref\"" -> /data/ref).
std::string display_value(const std::string& text) {
  if (text.empty() || text.front() != '"') return text;
  try {
    const YAML::Node n = YAML::Load(text);
    if (n.IsScalar()) return n.Scalar();
  } catch (const YAML::Exception&) {
  }
  return text;
}

std::string json_number_cell(const nlohmann::json& j) {
  if (j.is_number_integer()) return j.dump();
  if (j.is_number()) return number_cell(j.get<double>());
  return "";
}

bool parse_number(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

// A file name from a metric or parameter path: letters, digits, '.', '_' and '-' stay.
std::string file_stem(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  return out;
}

std::string parameters_text(const SweepRun& run, bool with_input, const fs::path& base) {
  std::string out;
  if (with_input) out = run.input.lexically_relative(base).string();
  for (const auto& [p, v] : run.parameters) out += fmt::format("{}{}={}", out.empty() ? "" : ", ", p, display_value(v));
  return out;
}

// Surface accuracy first: what a sweep over reconstruction options is usually about.
int metric_rank(const std::string& m) {
  if (!m.starts_with("surface_metrics.")) return 3;
  if (m.starts_with("surface_metrics.truth.") &&
      (m.ends_with(".distance.p95_mm") || m.ends_with(".distance.mean_mm") || m.ends_with(".volume_error_percent")))
    return 0;
  if (m.ends_with(".enclosed_volume_mm3") || m.ends_with(".area_mm2") || m.ends_with(".components") ||
      m.ends_with(".triangles"))
    return 1;
  return 2;
}

const char* kCss =
    "body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
    "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;font-size:13px}"
    "th{background:#eee}td.num{text-align:right;font-variant-numeric:tabular-nums}"
    ".complete{color:#1a7f37}.failed,.cancelled{color:#b42318}.running{color:#9a6700}.pending{color:#666}"
    ".plots,.thumbs{display:grid;grid-template-columns:repeat(auto-fill,minmax(320px,1fr));gap:1em}"
    ".thumbs{grid-template-columns:repeat(auto-fill,minmax(200px,1fr))}"
    "figure{margin:0}figure img{width:100%;border:1px solid #ddd}figcaption{font-size:12px;color:#444}"
    ".missing{height:120px;display:flex;align-items:center;justify-content:center;text-align:center;"
    "border:1px dashed #b55;color:#a33;background:#fbf3f3;font-size:13px;padding:0 .5em}";

}  // namespace

std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

void flatten_numeric_metrics(const nlohmann::json& j, const std::string& prefix, std::map<std::string, double>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      flatten_numeric_metrics(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
  } else if (j.is_number() && !prefix.empty()) {
    const double v = j.get<double>();
    if (std::isfinite(v)) out[prefix] = v;
  }
}

SweepRunResult read_sweep_run(const fs::path& run_dir, bool running) {
  SweepRunResult r;
  if (running) {
    r.status = "running";
    return r;
  }
  const fs::path manifest_file = run_dir / kManifestFile;
  const fs::path failure_file = run_dir / kSweepFailureFile;
  if (fs::is_regular_file(manifest_file)) {
    try {
      r.manifest = nlohmann::json::parse(read_file(manifest_file));
    } catch (const std::exception& e) {
      r.status = "pending";
      r.error = fmt::format("manifest.json is unreadable ({}); the run is to be redone", e.what());
      return r;
    }
    const std::string status = r.manifest.is_object() ? r.manifest.value("status", "") : "";
    if (status == "complete" || status == "failed" || status == "cancelled" || status == "running") {
      r.status = status;
    } else {
      r.status = "failed";
      r.error = fmt::format("manifest.json has no known status (got '{}')", status);
    }
    if (r.manifest.is_object() && r.manifest.contains("error") && r.manifest["error"].is_string())
      r.error = r.manifest["error"].get<std::string>();
    if (r.status == "complete" && fs::is_regular_file(run_dir / "metrics.json")) {
      try {
        flatten_numeric_metrics(nlohmann::json::parse(read_file(run_dir / "metrics.json")), "", r.metrics);
      } catch (const std::exception& e) {
        r.error = fmt::format("metrics.json is unreadable: {}", e.what());
      }
    }
    return r;
  }
  if (fs::is_regular_file(failure_file)) {
    r.status = "failed";
    try {
      nlohmann::json j = nlohmann::json::parse(read_file(failure_file));
      r.error = j.is_object() && j.contains("error") && j["error"].is_string() ? j["error"].get<std::string>()
                                                                               : "sweep_failure.json gives no error";
    } catch (const std::exception& e) {
      r.error = fmt::format("sweep_failure.json is unreadable: {}", e.what());
    }
    return r;
  }
  r.status = "pending";
  return r;
}

std::vector<std::string> default_plot_metrics(const std::vector<SweepRunResult>& results,
                                              const std::vector<std::string>& parameter_paths, std::size_t limit) {
  std::map<std::string, std::pair<double, double>> range;  // metric -> (min, max) over complete runs
  for (const auto& r : results) {
    if (r.status != "complete") continue;
    for (const auto& [k, v] : r.metrics) {
      auto [it, inserted] = range.emplace(k, std::make_pair(v, v));
      if (!inserted) {
        it->second.first = std::min(it->second.first, v);
        it->second.second = std::max(it->second.second, v);
      }
    }
  }
  std::vector<std::string> varying;
  for (const auto& [k, mm] : range) {
    const double scale = std::max({std::abs(mm.first), std::abs(mm.second), 1e-300});
    if (mm.second - mm.first <= 1e-9 * scale) continue;
    if (k.ends_with(".seconds") || k == "seconds") continue;  // timings vary with the machine, not the options
    if (std::find(parameter_paths.begin(), parameter_paths.end(), k) != parameter_paths.end()) continue;
    varying.push_back(k);
  }
  std::stable_sort(varying.begin(), varying.end(),
                   [](const std::string& a, const std::string& b) { return metric_rank(a) < metric_rank(b); });
  if (varying.size() > limit) varying.resize(limit);
  return varying;
}

namespace {

// A dorsal thumbnail of a complete run made from its skin.vtp and skeleton.vtp, for runs whose own report has
// no views (a sweep that turns per-run pictures off): OUT/report/thumbnails/<id>.png, rendered once. Returns
// the picture relative to OUT/report, or "" with `why` set.
std::string run_thumbnail(const fs::path& out, const SweepRun& run, const SweepRunResult& r, std::string& why) {
  const fs::path dir = out / "runs" / run.id;
  if (fs::is_regular_file(dir / "report" / "view_dorsal.png"))
    return fmt::format("../runs/{}/report/view_dorsal.png", run.id);
  if (r.status != "complete") {
    why = "run " + r.status;
    return "";
  }
  const fs::path png = out / "report" / "thumbnails" / (run.id + ".png");
  const std::string relative = "thumbnails/" + run.id + ".png";
  std::error_code ec;
  if (fs::exists(png) && fs::last_write_time(png, ec) >= fs::last_write_time(dir / "manifest.json", ec))
    return relative;
  std::vector<TriMesh> meshes;
  std::vector<qa::MeshLayer> layers;
  for (const auto& [name, colour, opacity] :
       {std::tuple{"skeleton", qa::kBoneColour, 1.0}, std::tuple{"skin", qa::kSkinColour, qa::kSkinOpacity}})
    if (fs::is_regular_file(dir / (std::string(name) + ".vtp"))) {
      meshes.push_back(io::read_mesh(dir / (std::string(name) + ".vtp")));
      layers.push_back({nullptr, colour, opacity, name});
    }
  for (std::size_t i = 0; i < layers.size(); ++i) layers[i].mesh = &meshes[i];
  if (layers.empty()) {
    why = "no skin.vtp or skeleton.vtp in the run";
    return "";
  }
  qa::RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.title = run.id;
  if (r.manifest.contains("truth")) {  // the specimen's axes, as the run's own pictures use them
    try {
      const auto axes = nlohmann::json::parse(read_file(r.manifest["truth"]["path"].get<std::string>())).at("axes");
      auto vec = [&](const char* k) { return glm::dvec3(axes[k][0], axes[k][1], axes[k][2]); };
      o.anterior = vec("anterior");
      o.left = vec("left");
      o.dorsal = vec("dorsal");
    } catch (const std::exception&) {
    }
  }
  try {
    fs::create_directories(png.parent_path());
    qa::render_meshes_png(layers, o, png);
  } catch (const std::exception& e) {
    why = e.what();
    return "";
  }
  return relative;
}

}  // namespace

namespace {

// The sweep's runs beside what each left in OUT/runs, as the tables, plots and captions show them.
struct SweepRuns {
  const SweepConfig& sweep;
  const std::vector<SweepRunResult>& results;  // one per run, in run order
  bool several_inputs;                         // then the input is one more thing that varies
  fs::path base;                               // the sweep file's folder: inputs are shown relative to it

  std::string input_text(const SweepRun& run) const { return run.input.lexically_relative(base).string(); }
};

std::vector<SweepRunResult> read_sweep_runs(const SweepConfig& sweep, const fs::path& out,
                                            const std::set<std::size_t>& running, SweepResultsSummary& summary) {
  std::vector<SweepRunResult> results;
  results.reserve(sweep.runs.size());
  for (const auto& run : sweep.runs) {
    results.push_back(read_sweep_run(out / "runs" / run.id, running.count(run.index) > 0));
    const std::string& s = results.back().status;
    if (s == "complete")
      ++summary.complete;
    else if (s == "failed")
      ++summary.failed;
    else if (s == "cancelled")
      ++summary.cancelled;
    else if (s == "running")
      ++summary.running;
    else
      ++summary.pending;
  }
  return results;
}

// The stage names of every run's manifest, in the order the runs ran them.
std::vector<std::string> stages_in_run_order(const std::vector<SweepRunResult>& results) {
  std::vector<std::string> stages;
  for (const auto& r : results)
    if (r.manifest.is_object() && r.manifest.contains("stages") && r.manifest["stages"].is_array())
      for (const auto& s : r.manifest["stages"]) {
        const std::string name = s.value("name", "");
        if (!name.empty() && std::find(stages.begin(), stages.end(), name) == stages.end()) stages.push_back(name);
      }
  return stages;
}

std::set<std::string> metric_names_of(const std::vector<SweepRunResult>& results) {
  std::set<std::string> metric_names;
  for (const auto& r : results)
    for (const auto& [k, v] : r.metrics) metric_names.insert(k);
  return metric_names;
}

std::vector<std::string> results_columns(const SweepConfig& sweep, const std::vector<std::string>& stages,
                                         const std::set<std::string>& metric_names) {
  std::vector<std::string> columns = {"run_id", "status", "error", "input"};
  for (const auto& p : sweep.parameter_paths) columns.push_back(p);
  columns.push_back("wall_seconds");
  columns.push_back("peak_rss_bytes");
  for (const auto& s : stages) columns.push_back("seconds." + s);
  const std::set<std::string> taken(columns.begin(), columns.end());
  // A metric named like a column already there (thresholds.air_tissue_hu is both a swept option and what the
  // thresholds stage reports using) keeps its own column, prefixed.
  for (const auto& m : metric_names) columns.push_back(taken.count(m) ? "metrics." + m : m);
  return columns;
}

// One run's row of results.csv, in the order of results_columns.
std::vector<std::string> results_cells(const SweepConfig& sweep, const SweepRun& run, const SweepRunResult& r,
                                       const std::vector<std::string>& stages,
                                       const std::set<std::string>& metric_names) {
  std::vector<std::string> cells = {run.id, r.status, r.error, run.input.string()};
  for (const auto& p : sweep.parameter_paths) cells.push_back(display_value(run.parameter(p)));
  const nlohmann::json& m = r.manifest;
  const bool has = m.is_object();
  cells.push_back(has && m.contains("wall_seconds") ? json_number_cell(m["wall_seconds"]) : "");
  cells.push_back(has && m.contains("memory") && m["memory"].is_object() && m["memory"].contains("peak_rss_bytes")
                      ? json_number_cell(m["memory"]["peak_rss_bytes"])
                      : "");
  for (const auto& s : stages) {
    std::string cell;
    if (has && m.contains("stages") && m["stages"].is_array())
      for (const auto& rec : m["stages"])
        if (rec.value("name", "") == s && rec.contains("seconds")) cell = json_number_cell(rec["seconds"]);
    cells.push_back(cell);
  }
  for (const auto& name : metric_names) {
    auto it = r.metrics.find(name);
    cells.push_back(it == r.metrics.end() ? "" : number_cell(it->second));
  }
  return cells;
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t c = 0; c < fields.size(); ++c) line += (c ? "," : "") + csv_field(fields[c]);
  return line + "\n";
}

// OUT/results.csv: one row per run; sets summary.columns and summary.csv.
void write_results_csv(const SweepRuns& runs, const fs::path& out, SweepResultsSummary& summary) {
  const std::vector<std::string> stages = stages_in_run_order(runs.results);
  const std::set<std::string> metric_names = metric_names_of(runs.results);
  summary.columns = results_columns(runs.sweep, stages, metric_names);
  std::string csv = csv_line(summary.columns);
  for (std::size_t i = 0; i < runs.sweep.runs.size(); ++i)
    csv += csv_line(results_cells(runs.sweep, runs.sweep.runs[i], runs.results[i], stages, metric_names));
  fs::create_directories(out);
  summary.csv = out / "results.csv";
  write_file_atomic(summary.csv, csv);
}

// The sweep's results.metrics, each noted when no run has it, or else the metrics that vary most usefully.
std::vector<std::string> metrics_to_plot(const SweepRuns& runs, SweepResultsSummary& summary) {
  std::vector<std::string> metrics = runs.sweep.result_metrics;
  if (metrics.empty()) return default_plot_metrics(runs.results, runs.sweep.parameter_paths);
  const std::set<std::string> metric_names = metric_names_of(runs.results);
  for (const auto& m : metrics)
    if (!metric_names.count(m))
      summary.notes.push_back(fmt::format("metric {} (results.metrics) is in no complete run's metrics.json", m));
  return metrics;
}

// The swept parameters with two numeric values or more ("~" and text are not numbers; runs with them are left
// out of the parameter's plots).
std::vector<std::string> numeric_parameters(const SweepConfig& sweep) {
  std::vector<std::string> numeric_params;
  for (const auto& p : sweep.parameter_paths) {
    std::set<double> distinct;
    for (const auto& run : sweep.runs) {
      double x;
      if (parse_number(run.parameter(p), x)) distinct.insert(x);
    }
    if (distinct.size() >= 2) numeric_params.push_back(p);
  }
  return numeric_params;
}

// The other things that vary make the series of a plot against p; zip partners move with p, so they are no
// series.
std::vector<std::string> series_parameters(const SweepConfig& sweep, const std::string& p) {
  const auto zipped = [&](const std::string& q) {
    return std::find(sweep.zip_paths.begin(), sweep.zip_paths.end(), q) != sweep.zip_paths.end();
  };
  std::vector<std::string> others;
  for (const auto& q : sweep.parameter_paths) {
    if (q == p) continue;
    if (zipped(p) && zipped(q)) continue;
    others.push_back(q);
  }
  return others;
}

// `metric` against `p` over the complete runs, one series per value of `others` (and of the input), each
// sorted by x and in the order its first run comes. Empty when no complete run has both.
qa::XyChart metric_chart(const SweepRuns& runs, const std::string& metric, const std::string& p,
                         const std::vector<std::string>& others) {
  std::vector<std::string> series_keys;
  std::map<std::string, qa::XySeries> series;
  for (std::size_t i = 0; i < runs.sweep.runs.size(); ++i) {
    const SweepRun& run = runs.sweep.runs[i];
    if (runs.results[i].status != "complete") continue;
    auto y = runs.results[i].metrics.find(metric);
    double x;
    if (y == runs.results[i].metrics.end() || !parse_number(run.parameter(p), x)) continue;
    std::string key = runs.several_inputs ? runs.input_text(run) : "";
    for (const auto& q : others)
      key += fmt::format("{}{}={}", key.empty() ? "" : ", ", q, display_value(run.parameter(q)));
    if (!series.count(key)) {
      series_keys.push_back(key);
      series[key].name = key.empty() ? metric : key;
    }
    series[key].points.push_back({x, y->second, ""});
  }
  qa::XyChart chart;
  // No title: the axis titles name both, and a full metric path would not fit above the plot.
  chart.x_axis.title = p;
  chart.y_axis.title = metric;
  for (std::size_t s = 0; s < series_keys.size(); ++s) {
    qa::XySeries xs = series[series_keys[s]];
    std::stable_sort(xs.points.begin(), xs.points.end(),
                     [](const qa::XyPoint& a, const qa::XyPoint& b) { return a.x < b.x; });
    xs.colour_index = s;
    chart.series.push_back(std::move(xs));
  }
  return chart;
}

struct Figure {
  std::string stem, caption;
};

// OUT/report/plots/<metric>_vs_<parameter>.{png,svg} for each metric and numeric parameter; summary.plots
// and summary.notes say what was drawn and what could not be. Returns the figures for the report.
std::vector<Figure> write_plots(const SweepRuns& runs, const std::vector<std::string>& metrics,
                                const fs::path& plots_dir, SweepResultsSummary& summary) {
  std::vector<Figure> figures;
  std::set<std::string> written;
  const std::vector<std::string> numeric_params = numeric_parameters(runs.sweep);
  for (const auto& metric : metrics) {
    for (const auto& p : numeric_params) {
      const std::vector<std::string> others = series_parameters(runs.sweep, p);
      const qa::XyChart chart = metric_chart(runs, metric, p, others);
      if (chart.series.empty()) {
        summary.notes.push_back(fmt::format("no complete run has {}: no plot against {}", metric, p));
        continue;
      }
      const std::string stem = file_stem(metric + "_vs_" + p);
      qa::write_xy_chart_png(chart, plots_dir / (stem + ".png"));
      write_file_atomic(plots_dir / (stem + ".svg"), qa::xy_chart_svg(chart));
      written.insert(stem + ".png");
      written.insert(stem + ".svg");
      summary.plots.push_back(plots_dir / (stem + ".png"));
      std::vector<std::string> by = others;
      if (runs.several_inputs) by.insert(by.begin(), "input");
      figures.push_back(
          {stem, fmt::format("{} vs {}{}", metric, p,
                             by.empty() ? "" : "; one line per value of " + join_alternatives(by, " and "))});
    }
  }
  // A plot of an earlier rebuild that is not drawn now would show stale results.
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(plots_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if ((name.ends_with(".png") || name.ends_with(".svg")) && !written.count(name)) fs::remove(entry.path(), ec);
  }
  return figures;
}

using qa::html_escape;

// The report's head, the sweep's description and a table of what it is and how far it got.
std::string html_overview(const SweepConfig& sweep, const SweepResultsSummary& summary) {
  const std::string title = fmt::format("ivorybill sweep - {}", sweep.name);
  std::string html = fmt::format(
      "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>{0}</title>\n<style>{1}</style>"
      "</head><body>\n<h1>{0}</h1>\n",
      html_escape(title), kCss);
  if (!sweep.description.empty()) html += fmt::format("<p>{}</p>\n", html_escape(sweep.description));
  html += "<table>\n";
  auto row = [&](const std::string& k, const std::string& v) {
    html += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", html_escape(k), html_escape(v));
  };
  row("sweep file", sweep.file.string());
  row("base pipeline", sweep.pipeline.string());
  row("runs", std::to_string(sweep.runs.size()));
  row("complete", std::to_string(summary.complete));
  row("failed", std::to_string(summary.failed + summary.cancelled) +
                    (summary.cancelled ? fmt::format(" ({} cancelled)", summary.cancelled) : ""));
  row("pending",
      std::to_string(summary.pending) + (summary.running ? fmt::format(" ({} running)", summary.running) : ""));
  for (const auto& s : sweep.fixed_sets) row("set", s);
  html += "</table>\n<p><a href='../results.csv'>results.csv</a></p>\n";
  return html;
}

// One row per run: its parameters, the first few plotted metrics and its error, linked to its own report.
std::string html_runs_table(const SweepRuns& runs, const fs::path& out, const std::vector<std::string>& metrics) {
  const SweepConfig& sweep = runs.sweep;
  const std::size_t key_metric_count = std::min<std::size_t>(metrics.size(), 6);
  std::string html = "<h2>Runs</h2>\n<table><tr><th>run</th><th>status</th>";
  if (runs.several_inputs) html += "<th>input</th>";
  for (const auto& p : sweep.parameter_paths) html += fmt::format("<th>{}</th>", html_escape(p));
  for (std::size_t k = 0; k < key_metric_count; ++k) html += fmt::format("<th>{}</th>", html_escape(metrics[k]));
  html += "<th>error</th></tr>\n";
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const SweepRun& run = sweep.runs[i];
    const SweepRunResult& r = runs.results[i];
    const bool has_report = fs::is_regular_file(out / "runs" / run.id / "report" / "index.html");
    html += "<tr><td>" +
            (has_report ? fmt::format("<a href='../runs/{0}/report/index.html'>{0}</a>", html_escape(run.id))
                        : html_escape(run.id)) +
            fmt::format("</td><td class='{0}'>{0}</td>", html_escape(r.status));
    if (runs.several_inputs) html += fmt::format("<td>{}</td>", html_escape(runs.input_text(run)));
    for (const auto& p : sweep.parameter_paths)
      html += fmt::format("<td class='num'>{}</td>", html_escape(display_value(run.parameter(p))));
    for (std::size_t k = 0; k < key_metric_count; ++k) {
      auto it = r.metrics.find(metrics[k]);
      html += fmt::format("<td class='num'>{}</td>", it == r.metrics.end() ? "" : fmt::format("{:.4g}", it->second));
    }
    html += fmt::format("<td>{}</td></tr>\n", html_escape(r.error));
  }
  html += "</table>\n";
  return html;
}

std::string html_plots(const std::vector<Figure>& figures, const std::vector<std::string>& notes) {
  std::string html = "<h2>Plots</h2>\n";
  if (figures.empty())
    html += "<p>No plots: no complete run yet, or no numeric parameter with two values or more.</p>\n";
  html += "<div class='plots'>\n";
  for (const auto& f : figures)
    html += fmt::format(
        "<figure><a href='plots/{0}.svg'><img src='plots/{0}.png' "
        "alt='{1}'></a><figcaption>{1}</figcaption></figure>\n",
        html_escape(f.stem), html_escape(f.caption));
  html += "</div>\n";
  if (!notes.empty()) {
    html += "<ul>\n";
    for (const auto& n : notes) html += fmt::format("<li>{}</li>\n", html_escape(n));
    html += "</ul>\n";
  }
  return html;
}

// A dorsal view of each run, or why there is none; renders the thumbnails that are missing.
std::string html_thumbnails(const SweepRuns& runs, const fs::path& out) {
  std::string html = "<h2>Dorsal views</h2>\n<div class='thumbs'>\n";
  for (std::size_t i = 0; i < runs.sweep.runs.size(); ++i) {
    const SweepRun& run = runs.sweep.runs[i];
    const std::string caption = fmt::format("{} ({}): {}", run.id, runs.results[i].status,
                                            parameters_text(run, runs.several_inputs, runs.base));
    std::string why;
    const std::string picture = run_thumbnail(out, run, runs.results[i], why);
    if (!picture.empty()) {
      html += fmt::format("<figure><a href='{0}'><img src='{0}' alt='{1}'></a><figcaption>{1}</figcaption></figure>\n",
                          html_escape(picture), html_escape(caption));
    } else {
      html += fmt::format("<figure><div class='missing'>missing: {}</div><figcaption>{}</figcaption></figure>\n",
                          html_escape(why), html_escape(caption));
    }
  }
  html += "</div>\n";
  return html;
}

}  // namespace

SweepResultsSummary write_sweep_results(const SweepConfig& sweep, const fs::path& out,
                                        const std::set<std::size_t>& running) {
  SweepResultsSummary summary;
  const std::vector<SweepRunResult> results = read_sweep_runs(sweep, out, running, summary);
  const SweepRuns runs{sweep, results, sweep.inputs.size() > 1, sweep.file.parent_path()};
  write_results_csv(runs, out, summary);

  const fs::path report_dir = out / "report";
  const fs::path plots_dir = report_dir / "plots";
  fs::create_directories(plots_dir);
  const std::vector<std::string> metrics = metrics_to_plot(runs, summary);
  summary.plotted_metrics = metrics;
  const std::vector<Figure> figures = write_plots(runs, metrics, plots_dir, summary);

  std::string html = html_overview(sweep, summary);
  html += html_runs_table(runs, out, metrics);
  html += html_plots(figures, summary.notes);
  html += html_thumbnails(runs, out);
  html += "</body></html>\n";
  summary.report = report_dir / "index.html";
  write_file_atomic(summary.report, html);
  return summary;
}

}  // namespace ivorybill::pipeline
