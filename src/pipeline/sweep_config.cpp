#include "pipeline/sweep_config.h"

#include <fnmatch.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <set>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/text.h"
#include "pipeline/config_reading.h"

namespace ivorybill::pipeline {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kTopLevelKeys = {"sweep", "description", "pipeline", "inputs", "set",  "grid",
                                                "zip",   "max_runs",    "results",  "slurm",  "cache"};

bool has_glob(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

// Paths matching `given` (relative to `base`): the components before the first one with *, ? or [..] name
// a folder, the rest are matched entry by entry (fnmatch; a leading dot must be matched explicitly).
std::vector<fs::path> expand_input(const std::string& given, const fs::path& base, std::string& problem) {
  const fs::path full = resolve_relative(given, base);
  if (!has_glob(full.string())) {
    if (input_exists(full)) return {full};
    problem = fmt::format("'{}' does not exist (looked for {})", given, full.string());
    return {};
  }
  std::vector<std::string> parts;
  for (const auto& part : full) parts.push_back(part.string());
  fs::path prefix;
  std::size_t first_glob = 0;
  while (first_glob < parts.size() && !has_glob(parts[first_glob])) prefix /= parts[first_glob++];
  if (!is_folder(prefix)) {
    problem = fmt::format("'{}': folder {} does not exist", given, prefix.string());
    return {};
  }
  std::vector<fs::path> current = {prefix};
  for (std::size_t i = first_glob; i < parts.size(); ++i) {
    const bool last = i + 1 == parts.size();
    std::vector<fs::path> next;
    for (const auto& dir : current) {
      if (!has_glob(parts[i])) {
        fs::path candidate = dir / parts[i];
        if (last ? input_exists(candidate) : is_folder(candidate)) next.push_back(candidate);
        continue;
      }
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (fnmatch(parts[i].c_str(), name.c_str(), FNM_PERIOD) != 0) continue;
        if (!last && !entry.is_directory()) continue;
        next.push_back(entry.path());
      }
    }
    std::sort(next.begin(), next.end());
    current = std::move(next);
  }
  if (current.empty()) problem = fmt::format("'{}' matches nothing (looked in {})", given, prefix.string());
  return current;
}

bool is_quoted(const YAML::Node& n) { return n.Tag() == "!"; }

std::string double_quoted(const std::string& s) {
  YAML::Emitter out;
  out << YAML::DoubleQuoted << s;
  return out.c_str();
}

// A value node as YAML text that reads back to the same node (plain stays plain, quoted stays quoted), so
// `--set path=<text>` parses exactly what the sweep file said (mappings as flow mappings).
std::optional<std::string> yaml_text(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "~";
  if (n.IsScalar()) {
    if (is_quoted(n)) return double_quoted(n.Scalar());
    const std::string& s = n.Scalar();
    try {
      YAML::Node back = YAML::Load(s);
      if (back.IsScalar() && !is_quoted(back) && back.Scalar() == s) return s;
    } catch (const YAML::Exception&) {
    }
    // A plain scalar that would not read back on its own ("a: b" inside a block): quoting keeps it text.
    return double_quoted(s);
  }
  if (n.IsSequence()) {
    std::string out = "[";
    for (std::size_t i = 0; i < n.size(); ++i) {
      auto e = yaml_text(n[i]);
      if (!e) return std::nullopt;
      out += (i ? ", " : "") + *e;
    }
    return out + "]";
  }
  if (n.IsMap()) {
    std::string out = "{";
    bool first = true;
    for (const auto& entry : n) {
      auto k = yaml_text(entry.first), v = yaml_text(entry.second);
      if (!k || !v) return std::nullopt;
      out += (first ? "" : ", ") + *k + ": " + *v;
      first = false;
    }
    return out + "}";
  }
  return std::nullopt;
}

// One option a path sets in the base pipeline.
struct Target {
  const StageConfig* stage = nullptr;
  const OptionSpec* spec = nullptr;
};

// "stage.key" against the base pipeline, with the family rule of ConfigOverrides: a name that is no stage
// addresses every stage named *_<name>. Empty with `problem` set when the path is not valid.
std::vector<Target> resolve_path(const PipelineConfig& base, const std::string& path, std::string& problem) {
  const auto dot = path.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == path.size() ||
      path.find_first_of("= \t") != std::string::npos) {
    problem =
        fmt::format("'{}' is not an option path; expected stage.key, e.g. skin_surface.smoothing_iterations", path);
    return {};
  }
  const std::string stage_name = path.substr(0, dot);
  const std::string key = path.substr(dot + 1);
  std::vector<const StageConfig*> stages;
  for (const auto& s : base.stages)
    if (s.definition->name == stage_name) stages = {&s};
  if (stages.empty())
    for (const auto& s : base.stages)
      if (s.definition->name.ends_with("_" + stage_name)) stages.push_back(&s);
  if (stages.empty()) {
    std::vector<std::string> all_paths, names;
    for (const auto& s : base.stages) {
      names.push_back(s.definition->name);
      for (const auto& k : s.definition->option_keys()) all_paths.push_back(s.definition->name + "." + k);
    }
    const std::string near = nearest_word(path, all_paths);
    problem =
        fmt::format("unknown stage '{}': the pipeline '{}' has no such stage{}; its stages: {}", stage_name, base.name,
                    near.empty() ? "" : fmt::format(" (did you mean {}?)", near), join_alternatives(names, ", "));
    return {};
  }
  std::vector<Target> targets;
  for (const StageConfig* s : stages) {
    const OptionSpec* spec = s->definition->find_option(key);
    if (!spec) {
      const std::vector<std::string> keys = s->definition->option_keys();
      const std::string near = nearest_word(key, keys);
      problem = fmt::format("stage {} has no option '{}'{}; its options: {}", s->definition->name, key,
                            near.empty() ? "" : fmt::format(" (did you mean {}.{}?)", s->definition->name, near),
                            join_alternatives(keys, ", "));
      return {};
    }
    targets.push_back({s, spec});
  }
  return targets;
}

// The values of one axis: explicit (a list) or a range, generated as text.
struct Axis {
  std::string section;  // "grid" or "zip"
  std::string path;
  YAML::Node where;
  std::vector<Target> targets;
  std::vector<std::string> texts;
  std::vector<YAML::Node> nodes;  // the explicit list's items (for line numbers); empty for a range
};

std::string number_text(double v) {
  if (v == 0) v = 0;  // no "-0"
  return fmt::format("{:.12g}", v);
}

// {from, to, step} or {from, to, count}, inclusive. Appends to axis.texts; false (problem reported) when invalid.
bool expand_range(const YAML::Node& node, const std::string& key_path, Axis& axis, ConfigProblems& problems) {
  static const std::vector<std::string> keys = {"from", "to", "step", "count"};
  bool ok = true;
  for (auto it = node.begin(); it != node.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it->first.Scalar()) == keys.end()) {
      problems.add_at(it->first, key_path, unknown_key_message(it->first.Scalar(), keys, "range key"));
      ok = false;
    }
  struct Number {
    bool given = false, integral = false;
    std::int64_t i = 0;
    double d = 0;
  };
  auto number = [&](const char* k) {
    Number n;
    YAML::Node v = node[k];
    if (!v.IsDefined()) return n;
    n.given = true;
    if (!v.IsScalar() || is_quoted(v) || !parse_plain_double(v.Scalar(), n.d)) {
      problems.add_at(
          v, key_path + "." + k,
          fmt::format("expected a plain number, got '{}'", v.IsScalar() ? v.Scalar() : "a list or mapping"));
      ok = false;
      n.given = false;
      return n;
    }
    n.integral = parse_plain_integer(v.Scalar(), n.i);
    return n;
  };
  Number from = number("from"), to = number("to"), step = number("step"), count = number("count");
  if (!ok) return false;
  if (!from.given || !to.given) {
    problems.add_at(node, key_path, "a range needs from and to, and step or count: {from: 0, to: 30, step: 10}");
    return false;
  }
  if (step.given == count.given) {
    problems.add_at(node, key_path,
                    "a range takes either step or count, not both nor neither: {from: 0, to: 30, step: 10}");
    return false;
  }
  if (from.d > to.d) {
    problems.add_at(node, key_path, fmt::format("from ({}) is greater than to ({}); ranges go upwards", from.d, to.d));
    return false;
  }
  constexpr double kMaxValues = 1e7;  // far above any max_runs a machine can run
  if (step.given) {
    if (step.d <= 0) {
      problems.add_at(node["step"], key_path + ".step", fmt::format("step must be > 0, got {}", step.d));
      return false;
    }
    const double n = std::floor((to.d - from.d) / step.d * (1 + 1e-12) + 1e-9) + 1;
    if (n > kMaxValues) {
      problems.add_at(node, key_path, fmt::format("the range has {:.0f} values; at most {:.0f}", n, kMaxValues));
      return false;
    }
    const bool integral = from.integral && to.integral && step.integral;
    for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k)
      axis.texts.push_back(integral ? std::to_string(from.i + static_cast<std::int64_t>(k) * step.i)
                                    : number_text(from.d + static_cast<double>(k) * step.d));
    return true;
  }
  if (!count.integral || count.i < 1 || static_cast<double>(count.i) > kMaxValues) {
    problems.add_at(
        node["count"], key_path + ".count",
        fmt::format("count must be a whole number between 1 and {:.0f}, got {}", kMaxValues, node["count"].Scalar()));
    return false;
  }
  if (count.i == 1) {
    if (from.d != to.d) {
      problems.add_at(node, key_path, "count 1 needs from == to; give count >= 2 to span the range");
      return false;
    }
    axis.texts.push_back(from.integral ? std::to_string(from.i) : number_text(from.d));
    return true;
  }
  const std::int64_t gaps = count.i - 1;
  const bool integral = from.integral && to.integral && (to.i - from.i) % gaps == 0;
  for (std::int64_t k = 0; k < count.i; ++k) {
    if (integral)
      axis.texts.push_back(std::to_string(from.i + k * ((to.i - from.i) / gaps)));
    else  // the last value is exactly `to`, not from + n * step with rounding error
      axis.texts.push_back(number_text(
          k == gaps ? to.d : from.d + (to.d - from.d) * static_cast<double>(k) / static_cast<double>(gaps)));
  }
  return true;
}

// Checks one value of a path against the option schema of each stage it sets (the check load_pipeline
// makes, here with the sweep file's line). Returns the text to pass in --set (input paths made absolute,
// relative to the sweep file) or nullopt when the value is not allowed.
std::optional<std::string> checked_value(const YAML::Node& value, const std::string& text,
                                         const std::vector<Target>& targets, const fs::path& base,
                                         const std::string& key_path, int line, ConfigProblems& problems) {
  std::string out = text;
  for (const Target& t : targets) {
    std::string problem;
    std::optional<OptionValue> v = parse_option_value(value, *t.spec, problem);
    const std::string where = targets.size() > 1 ? fmt::format(" (for {})", t.stage->definition->name) : "";
    if (!v) {
      problems.add(line, key_path, problem + where);
      return std::nullopt;
    }
    if (t.spec->type == OptionType::input_path && std::holds_alternative<std::string>(*v) &&
        !std::get<std::string>(*v).empty()) {
      const fs::path resolved = resolve_relative(std::get<std::string>(*v), base);
      if (!input_exists(resolved)) {
        problems.add(
            line, key_path,
            fmt::format("'{}' does not exist (looked for {}){}", std::get<std::string>(*v), resolved.string(), where));
        return std::nullopt;
      }
      out = double_quoted(resolved.string());
    }
  }
  return out;
}

std::size_t saturating_multiply(std::size_t a, std::size_t b) {
  if (a != 0 && b > std::numeric_limits<std::size_t>::max() / a) return std::numeric_limits<std::size_t>::max();
  return a * b;
}

}  // namespace

std::string sweep_run_id(std::size_t index, std::size_t run_count) {
  int width = 4;
  for (std::size_t n = run_count > 0 ? run_count - 1 : 0; n >= 10000; n /= 10) ++width;
  return fmt::format("run-{:0{}}", index, width);
}

ConfigOverrides SweepRun::overrides(const SweepConfig& sweep) const {
  ConfigOverrides o;
  o.input = input;
  o.sets = sweep.fixed_sets;
  for (const auto& [path, value] : parameters) o.sets.push_back(path + "=" + value);
  return o;
}

std::string SweepRun::parameter(const std::string& path) const {
  for (const auto& [p, v] : parameters)
    if (p == path) return v;
  return "";
}

nlohmann::json SweepConfig::to_json() const {
  nlohmann::json j;
  j["format"] = "ivorybill-sweep/1";
  j["sweep"] = name;
  j["description"] = description;
  j["file"] = file.string();
  j["pipeline"] = {{"file", pipeline.string()}, {"sha256", pipeline_sha256}};
  j["hash"] = hash();
  nlohmann::json in = nlohmann::json::array();
  for (const auto& p : inputs) in.push_back(p.string());
  j["inputs"] = in;
  j["set"] = fixed_sets;
  j["parameters"] = parameter_paths;
  j["zip"] = zip_paths;
  j["max_runs"] = max_runs;
  j["results"] = {{"metrics", result_metrics}};
  j["slurm"] = {{"partition", slurm.partition},
                {"time", slurm.time},
                {"mem_mb", slurm.mem_mb},
                {"cpus", slurm.cpus},
                {"throttle", slurm.throttle}};
  j["cache"] = {{"dir", cache_dir.string()}, {"max_bytes", cache_max_bytes}};
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : runs) {
    nlohmann::json params = nlohmann::json::object();
    for (const auto& [p, v] : r.parameters) params[p] = v;
    rs.push_back({{"index", r.index}, {"id", r.id}, {"input", r.input.string()}, {"parameters", params}});
  }
  j["run_count"] = runs.size();
  j["runs"] = rs;
  return j;
}

std::string SweepConfig::hash() const {
  nlohmann::json j;
  j["pipeline"] = pipeline.string();
  j["pipeline_sha256"] = pipeline_sha256;
  j["set"] = fixed_sets;
  nlohmann::json rs = nlohmann::json::array();
  for (const auto& r : runs) {
    nlohmann::json params = nlohmann::json::array();
    for (const auto& [p, v] : r.parameters) params.push_back({p, v});
    rs.push_back({r.id, r.input.string(), params});
  }
  j["runs"] = rs;
  return sha256_hex(j.dump());
}

namespace {

// A sweep file being read. Problems are gathered, not thrown one at a time, so that a user sees every
// mistake in the file at once: each step adds what it finds and leaves out what it could not read.
struct SweepFile {
  SweepFile(const fs::path& file, const fs::path& base)
      : file(file), base(base), problems(file.string(), "sweep file") {}

  const fs::path& file;  // as given (messages name it so)
  const fs::path base;   // relative paths in the file are relative to its folder
  ConfigProblems problems;
  YAML::Node root;
  // (stage, key) -> (key path, line) of the entry that sets it: see claim().
  std::map<std::pair<std::string, std::string>, std::pair<std::string, int>> set_by;

  std::optional<std::string> text_at(const YAML::Node& n, const std::string& key_path) {
    if (!n.IsScalar()) {
      problems.add_at(n, key_path, "expected text");
      return std::nullopt;
    }
    return n.Scalar();
  }

  std::optional<std::int64_t> integer_at(const YAML::Node& n, const std::string& key_path, std::int64_t min,
                                         std::int64_t max) {
    std::int64_t v = 0;
    if (!n.IsScalar() || is_quoted(n) || !parse_plain_integer(n.Scalar(), v) || v < min || v > max) {
      problems.add_at(n, key_path,
                      fmt::format("got '{}'; expected a whole number between {} and {}",
                                  n.IsScalar() ? n.Scalar() : "a list or mapping", min, max));
      return std::nullopt;
    }
    return v;
  }

  // root[key] when it is a mapping (its unknown keys reported unless `allowed` is empty), else an undefined
  // node.
  YAML::Node mapping_at(const char* key, const std::vector<std::string>& allowed) {
    YAML::Node n = root[key];
    if (!n.IsDefined() || n.IsNull()) return YAML::Node();
    if (!n.IsMap()) {
      problems.add_at(n, key, "expected a mapping");
      return YAML::Node();
    }
    if (!allowed.empty())
      for (auto it = n.begin(); it != n.end(); ++it)
        if (std::find(allowed.begin(), allowed.end(), it->first.Scalar()) == allowed.end())
          problems.add_at(it->first, fmt::format("{}.{}", key, it->first.Scalar()),
                          unknown_key_message(it->first.Scalar(), allowed, "key"));
    return n;
  }

  // Each option is given once: a path in set and grid, or "surface.method" beside "skin_surface.method",
  // would leave the winner to the order of --set.
  bool claim(const std::vector<Target>& targets, const std::string& key_path, const YAML::Node& where) {
    bool ok = true;
    for (const Target& t : targets) {
      auto [pos, inserted] = set_by.emplace(std::make_pair(t.stage->definition->name, t.spec->key),
                                            std::make_pair(key_path, ConfigProblems::line_of(where)));
      if (!inserted) {
        problems.add_at(where, key_path,
                        fmt::format("sets {}.{}, which {} (line {}) sets already; give each option once",
                                    t.stage->definition->name, t.spec->key, pos->second.first, pos->second.second));
        ok = false;
      }
    }
    return ok;
  }
};

// Parses the file; not YAML or not a mapping ends the reading at once.
void read_root(SweepFile& f) {
  f.root = load_config_file(f.file);
  if (!f.root.IsMap())
    throw ConfigError(fmt::format("{}: a sweep file is a mapping with keys {}", f.file.string(),
                                  join_alternatives(kTopLevelKeys, ", ")));
  find_duplicate_keys(f.root, "", f.problems);
  for (auto it = f.root.begin(); it != f.root.end(); ++it)
    if (std::find(kTopLevelKeys.begin(), kTopLevelKeys.end(), it->first.Scalar()) == kTopLevelKeys.end())
      f.problems.add_at(it->first, it->first.Scalar(), unknown_key_message(it->first.Scalar(), kTopLevelKeys, "key"));
}

void read_name_and_pipeline(SweepFile& f, SweepConfig& sweep) {
  if (!f.root["sweep"].IsDefined())
    f.problems.add(0, "sweep", "missing; give the sweep a name, e.g. sweep: thresholds");
  else if (auto t = f.text_at(f.root["sweep"], "sweep"))
    sweep.name = *t;
  if (f.root["description"].IsDefined())
    if (auto t = f.text_at(f.root["description"], "description")) sweep.description = *t;

  if (!f.root["pipeline"].IsDefined()) {
    f.problems.add(0, "pipeline", "missing; name the base pipeline, e.g. pipeline: ../pipelines/reconstruct.yaml");
  } else if (auto t = f.text_at(f.root["pipeline"], "pipeline")) {
    sweep.pipeline = resolve_relative(*t, f.base);
    if (!is_file(sweep.pipeline)) {
      f.problems.add_at(f.root["pipeline"], "pipeline",
                        fmt::format("'{}' does not exist (looked for {})", *t, sweep.pipeline.string()));
      sweep.pipeline.clear();
    }
  }
}

void read_inputs(SweepFile& f, SweepConfig& sweep) {
  YAML::Node in = f.root["inputs"];
  if (!in.IsDefined()) return;
  std::vector<YAML::Node> items;
  if (in.IsScalar())
    items.push_back(in);
  else if (in.IsSequence())
    for (const auto& i : in) items.push_back(i);
  if (!in.IsScalar() && !in.IsSequence())
    f.problems.add_at(in, "inputs", "expected a list of paths or globs");
  else if (items.empty())
    f.problems.add_at(in, "inputs", "the list is empty; leave inputs out to use the base pipeline's input");
  std::set<fs::path> seen;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string key_path = in.IsScalar() ? "inputs" : fmt::format("inputs[{}]", i);
    auto t = f.text_at(items[i], key_path);
    if (!t) continue;
    std::string problem;
    // Overlapping globs name a scan once: its first place decides its order.
    for (auto& p : expand_input(*t, f.base, problem))
      if (seen.insert(p).second) sweep.inputs.push_back(p);
    if (!problem.empty()) f.problems.add_at(items[i], key_path, problem);
  }
}

void read_max_runs_and_results(SweepFile& f, SweepConfig& sweep) {
  if (f.root["max_runs"].IsDefined())
    if (auto v = f.integer_at(f.root["max_runs"], "max_runs", 1, std::numeric_limits<std::int64_t>::max()))
      sweep.max_runs = static_cast<std::size_t>(*v);
  YAML::Node r = f.mapping_at("results", {"metrics"});
  if (!r.IsMap() || !r["metrics"].IsDefined()) return;
  YAML::Node m = r["metrics"];
  if (!m.IsSequence()) {
    f.problems.add_at(m, "results.metrics",
                      "expected a list of metric paths, e.g. [surface_metrics.truth.skin.distance.p95_mm]");
    return;
  }
  for (std::size_t i = 0; i < m.size(); ++i)
    if (auto t = f.text_at(m[i], fmt::format("results.metrics[{}]", i))) {
      if (t->empty())
        f.problems.add_at(m[i], fmt::format("results.metrics[{}]", i), "empty metric path");
      else
        sweep.result_metrics.push_back(*t);
    }
}

void read_slurm(SweepFile& f, SweepConfig& sweep) {
  YAML::Node s = f.mapping_at("slurm", {"partition", "time", "mem_mb", "cpus", "throttle"});
  if (!s.IsMap()) return;
  if (s["partition"].IsDefined())
    if (auto t = f.text_at(s["partition"], "slurm.partition")) sweep.slurm.partition = *t;
  if (s["time"].IsDefined())
    if (auto t = f.text_at(s["time"], "slurm.time")) {
      // sbatch --time forms: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S
      static const std::regex slurm_time(R"(^(\d+|\d+:\d+|\d+:\d+:\d+|\d+-\d+|\d+-\d+:\d+|\d+-\d+:\d+:\d+)$)");
      if (std::regex_match(*t, slurm_time))
        sweep.slurm.time = *t;
      else
        f.problems.add_at(s["time"], "slurm.time",
                          fmt::format("got '{}'; expected a Slurm time: MM, HH:MM:SS, D-HH or D-HH:MM:SS", *t));
    }
  if (s["mem_mb"].IsDefined())
    if (auto v = f.integer_at(s["mem_mb"], "slurm.mem_mb", 0, std::int64_t{1} << 40))
      sweep.slurm.mem_mb = static_cast<std::uint64_t>(*v);
  if (s["cpus"].IsDefined())
    if (auto v = f.integer_at(s["cpus"], "slurm.cpus", 1, 4096)) sweep.slurm.cpus = static_cast<int>(*v);
  if (s["throttle"].IsDefined())
    if (auto v = f.integer_at(s["throttle"], "slurm.throttle", 0, 1000000)) sweep.slurm.throttle = static_cast<int>(*v);
}

void read_cache(SweepFile& f, SweepConfig& sweep) {
  YAML::Node c = f.mapping_at("cache", {"dir", "max_gb"});
  if (!c.IsMap()) return;
  if (c["dir"].IsDefined())
    if (auto t = f.text_at(c["dir"], "cache.dir"); t && !t->empty()) sweep.cache_dir = resolve_relative(*t, f.base);
  if (c["max_gb"].IsDefined()) {
    double gb = 0;
    if (!c["max_gb"].IsScalar() || is_quoted(c["max_gb"]) || !parse_plain_double(c["max_gb"].Scalar(), gb) || gb <= 0 ||
        gb > 1e6)
      f.problems.add_at(c["max_gb"], "cache.max_gb",
                        fmt::format("got '{}'; expected a number of GB (10^9 bytes) above 0 and at most 1e6",
                                    c["max_gb"].IsScalar() ? c["max_gb"].Scalar() : "a list or mapping"));
    else
      sweep.cache_max_bytes = static_cast<std::uint64_t>(gb * 1e9);
  }
}

// Option paths are checked against the base pipeline's stages, so nothing further can be read without it:
// when it does not load, this throws the problems found so far.
PipelineConfig load_base_pipeline(SweepFile& f, SweepConfig& sweep) {
  std::optional<PipelineConfig> pipeline_config;
  if (!sweep.pipeline.empty()) {
    sweep.pipeline_sha256 = sha256_file(sweep.pipeline);
    ConfigOverrides o;
    if (!sweep.inputs.empty()) o.input = sweep.inputs.front();  // the base's own input need not exist then
    try {
      pipeline_config = load_pipeline(sweep.pipeline, o);
    } catch (const ConfigError& e) {
      f.problems.add_at(f.root["pipeline"], "pipeline", fmt::format("the base pipeline does not load: {}", e.what()));
    }
  }
  if (!pipeline_config) {
    f.problems.throw_if_any();
    throw ConfigError(fmt::format("{}: no base pipeline", f.file.string()));  // unreachable: a problem was added
  }
  if (sweep.inputs.empty()) sweep.inputs.push_back(pipeline_config->input);
  return std::move(*pipeline_config);
}

void read_fixed_sets(SweepFile& f, const PipelineConfig& pipeline, SweepConfig& sweep) {
  YAML::Node s = f.mapping_at("set", {});
  if (!s.IsMap()) return;
  for (auto it = s.begin(); it != s.end(); ++it) {
    const std::string path = it->first.Scalar();
    const std::string key_path = "set." + path;
    std::string problem;
    std::vector<Target> targets = resolve_path(pipeline, path, problem);
    if (targets.empty()) {
      f.problems.add_at(it->first, key_path, problem);
      continue;
    }
    if (!f.claim(targets, key_path, it->first)) continue;
    auto text = yaml_text(it->second);
    if (!text) {
      f.problems.add_at(it->second, key_path, "a mapping is no option's value");
      continue;
    }
    if (auto v = checked_value(it->second, *text, targets, f.base, key_path, ConfigProblems::line_of(it->second),
                               f.problems))
      sweep.fixed_sets.push_back(path + "=" + *v);
  }
}

// An axis given as a list of values: into axis.texts and axis.nodes.
bool read_listed_values(SweepFile& f, const YAML::Node& values, const std::string& key_path, Axis& axis) {
  if (values.size() == 0) {
    f.problems.add_at(values, key_path, "empty axis: give at least one value");
    return false;
  }
  bool ok = true;
  for (std::size_t i = 0; i < values.size(); ++i) {
    auto text = yaml_text(values[i]);
    if (!text) {
      f.problems.add_at(values[i], fmt::format("{}[{}]", key_path, i), "a mapping is no option's value");
      ok = false;
      continue;
    }
    axis.texts.push_back(*text);
    axis.nodes.push_back(values[i]);
  }
  return ok;
}

// Every value against the option's schema, with this file's line: a value out of range fails now, with the
// option's own message, not when its run starts. Each text becomes the one to pass in --set.
bool check_axis_values(SweepFile& f, const YAML::Node& values, const std::string& key_path, Axis& axis) {
  bool ok = true;
  std::set<std::string> distinct;
  for (std::size_t i = 0; i < axis.texts.size(); ++i) {
    if (!distinct.insert(axis.texts[i]).second) {
      f.problems.add_at(axis.nodes.empty() ? values : axis.nodes[i], fmt::format("{}[{}]", key_path, i),
                        fmt::format("value {} is given twice; each value once", axis.texts[i]));
      ok = false;
      continue;
    }
    const YAML::Node value = axis.nodes.empty() ? YAML::Load(axis.texts[i]) : axis.nodes[i];
    const int line = ConfigProblems::line_of(axis.nodes.empty() ? values : axis.nodes[i]);
    auto checked =
        checked_value(value, axis.texts[i], axis.targets, f.base, fmt::format("{}[{}]", key_path, i), line, f.problems);
    if (!checked)
      ok = false;
    else
      axis.texts[i] = *checked;
  }
  return ok;
}

// One `path: values` entry of grid or zip; nullopt (problems added) when the path or any value is not valid.
std::optional<Axis> read_axis(SweepFile& f, const PipelineConfig& pipeline, const char* section, const YAML::Node& path,
                              const YAML::Node& values) {
  Axis axis;
  axis.section = section;
  axis.path = path.Scalar();
  axis.where = path;
  const std::string key_path = std::string(section) + "." + axis.path;
  std::string problem;
  axis.targets = resolve_path(pipeline, axis.path, problem);
  if (axis.targets.empty()) {
    f.problems.add_at(path, key_path, problem);
    return std::nullopt;
  }
  if (!f.claim(axis.targets, key_path, path)) return std::nullopt;
  if (values.IsSequence()) {
    if (!read_listed_values(f, values, key_path, axis)) return std::nullopt;
  } else if (values.IsMap()) {
    if (!expand_range(values, key_path, axis, f.problems)) return std::nullopt;
  } else {
    f.problems.add_at(values, key_path,
                      "expected a list of values [a, b, c] or a range {from: 0, to: 30, step: 10}; a single value "
                      "belongs in set:");
    return std::nullopt;
  }
  if (!check_axis_values(f, values, key_path, axis)) return std::nullopt;
  return axis;
}

// The grid axes in file order, then the zip axes.
std::vector<Axis> read_axes(SweepFile& f, const PipelineConfig& pipeline) {
  std::vector<Axis> axes;
  for (const char* section : {"grid", "zip"}) {
    YAML::Node m = f.mapping_at(section, {});
    if (!m.IsMap()) continue;
    if (m.size() == 0) f.problems.add_at(m, section, "no axes; give at least one path: [values] or leave it out");
    for (auto it = m.begin(); it != m.end(); ++it)
      if (auto axis = read_axis(f, pipeline, section, it->first, it->second)) axes.push_back(std::move(*axis));
  }
  return axes;
}

// Zip axes vary together and need equal lengths. Returns the first zip axis's length (0 without a zip).
std::size_t zip_length_of(SweepFile& f, const std::vector<Axis>& axes) {
  std::size_t zip_length = 0;
  std::string zip_first;
  for (const Axis& a : axes) {
    if (a.section != "zip") continue;
    if (zip_first.empty()) {
      zip_first = a.path;
      zip_length = a.texts.size();
    } else if (a.texts.size() != zip_length) {
      f.problems.add_at(a.where, "zip." + a.path,
                        fmt::format("has {} values but zip.{} has {}; zip axes vary together and need equal lengths",
                                    a.texts.size(), zip_first, zip_length));
    }
  }
  return zip_length;
}

// The run count, computed before anything is expanded (saturating at the largest size_t). Above max_runs it
// is a problem unless `force`. Throws every problem found in the file.
std::size_t count_runs(SweepFile& f, const SweepConfig& sweep, const std::vector<Axis>& axes, std::size_t zip_length,
                       bool force) {
  std::size_t count = sweep.inputs.size();
  for (const Axis& a : axes)
    if (a.section == "grid") count = saturating_multiply(count, a.texts.size());
  if (zip_length > 0) count = saturating_multiply(count, zip_length);
  if (count > sweep.max_runs && !force) {
    std::string factors = fmt::format("{} input{}", sweep.inputs.size(), sweep.inputs.size() == 1 ? "" : "s");
    for (const Axis& a : axes)
      if (a.section == "grid") factors += fmt::format(" x {} ({})", a.texts.size(), a.path);
    if (zip_length > 0) factors += fmt::format(" x {} (zip)", zip_length);
    f.problems.add_at(
        f.root["max_runs"].IsDefined() ? f.root["max_runs"] : f.root, "max_runs",
        fmt::format(
            "the sweep expands to {} runs ({}), above max_runs {}; raise max_runs in the file or pass "
            "--force to run them all",
            count == std::numeric_limits<std::size_t>::max() ? std::string("more than 2^64") : std::to_string(count),
            factors, sweep.max_runs));
  }
  f.problems.throw_if_any();
  if (count == std::numeric_limits<std::size_t>::max())
    throw ConfigError(fmt::format("{}: the sweep expands to more runs than can be counted", f.file.string()));
  return count;
}

// Inputs outermost, grid axes in file order (last fastest), then the zip.
void expand_runs(const std::vector<Axis>& axes, std::size_t zip_length, std::size_t count, SweepConfig& sweep) {
  std::vector<const Axis*> grid, zip;
  for (const Axis& a : axes) (a.section == "grid" ? grid : zip).push_back(&a);
  std::size_t grid_count = 1;
  for (const Axis* a : grid) grid_count *= a->texts.size();
  const std::size_t zip_count = std::max<std::size_t>(zip_length, 1);
  sweep.runs.reserve(count);
  for (const auto& input : sweep.inputs)
    for (std::size_t g = 0; g < grid_count; ++g)
      for (std::size_t z = 0; z < zip_count; ++z) {
        SweepRun run;
        run.index = sweep.runs.size();
        run.id = sweep_run_id(run.index, count);
        run.input = input;
        std::vector<std::size_t> digit(grid.size());
        std::size_t rest = g;
        for (std::size_t a = grid.size(); a-- > 0;) {
          digit[a] = rest % grid[a]->texts.size();
          rest /= grid[a]->texts.size();
        }
        for (std::size_t a = 0; a < grid.size(); ++a)
          run.parameters.emplace_back(grid[a]->path, grid[a]->texts[digit[a]]);
        for (const Axis* a : zip) run.parameters.emplace_back(a->path, a->texts[z]);
        sweep.runs.push_back(std::move(run));
      }
}

// The first run through the pipeline loader itself, so nothing the schema check missed waits for run time.
void load_first_run(const fs::path& file, const SweepConfig& sweep) {
  try {
    load_run_config(sweep, sweep.runs.front());
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("{}: {} ({}) does not load: {}", file.string(), sweep.runs.front().id,
                                  sweep.runs.front().input.string(), e.what()));
  }
}

}  // namespace

SweepConfig load_sweep(const fs::path& file, bool force) {
  if (!is_file(file)) throw ConfigError(fmt::format("sweep file {} does not exist or is not a file", file.string()));
  SweepConfig sweep;
  sweep.file = fs::absolute(file).lexically_normal();
  SweepFile f(file, sweep.file.parent_path());
  read_root(f);
  read_name_and_pipeline(f, sweep);
  read_inputs(f, sweep);
  read_max_runs_and_results(f, sweep);
  read_slurm(f, sweep);
  read_cache(f, sweep);

  const PipelineConfig pipeline = load_base_pipeline(f, sweep);
  read_fixed_sets(f, pipeline, sweep);
  const std::vector<Axis> axes = read_axes(f, pipeline);
  const std::size_t zip_length = zip_length_of(f, axes);
  for (const Axis& a : axes) {
    sweep.parameter_paths.push_back(a.path);
    if (a.section == "zip") sweep.zip_paths.push_back(a.path);
  }

  const std::size_t count = count_runs(f, sweep, axes, zip_length, force);
  expand_runs(axes, zip_length, count, sweep);
  load_first_run(file, sweep);
  return sweep;
}

PipelineConfig load_run_config(const SweepConfig& sweep, const SweepRun& run) {
  return load_pipeline(sweep.pipeline, run.overrides(sweep));
}

}  // namespace ivorybill::pipeline
