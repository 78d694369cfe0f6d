#include "pipeline/pipeline_config.h"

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

const std::vector<std::string> kTopLevelKeys = {"pipeline", "description", "input", "truth", "stages"};

void apply_option(StageConfig& stage, const std::string& key, const YAML::Node& value, const SourceLocation& where,
                  ConfigProblems& problems, const std::filesystem::path& base) {
  const StageDefinition& def = *stage.definition;
  const std::string path = fmt::format("stages.{}.{}", def.name, key);
  const OptionSpec* spec = def.find_option(key);
  if (!spec) {
    problems.add(where, path, unknown_key_message(key, def.option_keys(), "option"));
    return;
  }
  std::string problem;
  std::optional<OptionValue> v = parse_option_value(value, *spec, problem);
  if (!v) {
    problems.add(where, path, problem);
    return;
  }
  if (spec->type == OptionType::input_path && std::holds_alternative<std::string>(*v) &&
      !std::get<std::string>(*v).empty()) {
    auto resolved = resolve_relative(std::get<std::string>(*v), base);
    if (!input_exists(resolved)) {
      problems.add(where, path,
                   fmt::format("'{}' does not exist (looked for {})", std::get<std::string>(*v), resolved.string()));
      return;
    }
    *v = resolved.string();
  }
  stage.options.set(key, std::move(*v));
  stage.set_at[key] = where;
}

void apply_set(PipelineConfig& config, const std::string& assignment, ConfigProblems& problems) {
  SourceLocation where{"--set " + assignment, 0};
  auto eq = assignment.find('=');
  auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq) {
    problems.add(where, assignment, "expected stage.key=value, e.g. hu_statistics.bin_width_hu=5");
    return;
  }
  std::string stage_name = assignment.substr(0, dot);
  std::string key = assignment.substr(dot + 1, eq - dot - 1);
  std::string text = assignment.substr(eq + 1);
  // A name that is no stage of the pipeline addresses the family of stages named *_<name>: `surface`
  // sets skin_surface and skeleton_surface alike, `mask` skin_mask and bone_mask.
  std::vector<StageConfig*> targets;
  std::vector<std::string> present;
  for (auto& s : config.stages) {
    present.push_back(s.definition->name);
    if (s.definition->name == stage_name) targets = {&s};
  }
  if (targets.empty())
    for (auto& s : config.stages)
      if (s.definition->name.ends_with("_" + stage_name)) targets.push_back(&s);
  if (targets.empty()) {
    problems.add(where, stage_name, unknown_key_message(stage_name, present, "stage of this pipeline"));
    return;
  }
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    problems.add(where, fmt::format("stages.{}.{}", stage_name, key),
                 fmt::format("value '{}' is not valid YAML: {}", text, e.msg));
    return;
  }
  // --set paths are relative to where the user typed the command.
  for (StageConfig* stage : targets) apply_option(*stage, key, value, where, problems, std::filesystem::current_path());
}

void emit(YAML::Emitter& out, const OptionValue& v) {
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          out << YAML::Null;
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          out << YAML::Flow << YAML::BeginSeq;
          for (double d : x) out << d;
          out << YAML::EndSeq;
        } else if constexpr (std::is_same_v<T, NumberFields>) {
          out << YAML::Flow << YAML::BeginMap;
          for (const auto& [name, d] : x) out << YAML::Key << name << YAML::Value << d;
          out << YAML::EndMap;
        } else if constexpr (std::is_same_v<T, NameFields>) {
          out << YAML::Flow << YAML::BeginMap;
          for (const auto& [name, text] : x) out << YAML::Key << name << YAML::Value << YAML::DoubleQuoted << text;
          out << YAML::EndMap;
        } else if constexpr (std::is_same_v<T, std::string>) {
          out << YAML::DoubleQuoted << x;
        } else {
          out << x;
        }
      },
      v);
}

}  // namespace

PipelineConfig load_pipeline(const std::filesystem::path& file, const ConfigOverrides& overrides) {
  if (!is_file(file)) throw ConfigError(fmt::format("pipeline file {} does not exist or is not a file", file.string()));
  PipelineConfig config;
  config.file = std::filesystem::absolute(file).lexically_normal();
  const std::filesystem::path base = config.file.parent_path();
  ConfigProblems problems(file.string(), "pipeline configuration");

  YAML::Node root = load_config_file(file);
  if (!root.IsMap())
    throw ConfigError(fmt::format("{}: a pipeline file is a mapping with keys {}", file.string(),
                                  join_alternatives(kTopLevelKeys, ", ")));
  find_duplicate_keys(root, "", problems);

  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (std::find(kTopLevelKeys.begin(), kTopLevelKeys.end(), key) == kTopLevelKeys.end())
      problems.add_at(it->first, key, unknown_key_message(key, kTopLevelKeys, "key"));
  }

  auto text_field = [&](const char* key, bool required) -> std::string {
    YAML::Node n = root[key];
    if (!n.IsDefined()) {
      if (required) problems.add({file.string(), 0}, key, "missing; it is required");
      return "";
    }
    if (!n.IsScalar()) {
      problems.add_at(n, key, "expected text");
      return "";
    }
    return n.Scalar();
  };
  config.name = text_field("pipeline", true);
  config.description = text_field("description", false);

  if (overrides.input) {
    config.input = std::filesystem::absolute(*overrides.input).lexically_normal();
    config.input_location = {"--input", 0};
  } else {
    std::string given = text_field("input", true);
    if (!given.empty()) {
      config.input = resolve_relative(given, base);
      config.input_location = problems.at(root["input"]);
    }
  }
  if (!config.input.empty() && !input_exists(config.input))
    problems.add(config.input_location, "input", fmt::format("{} does not exist", config.input.string()));

  // Ground truth (a phantom's truth.json): given, or found beside the input as `ivorybill phantom` writes it.
  if (overrides.truth) {
    config.truth = std::filesystem::absolute(*overrides.truth).lexically_normal();
    if (!is_file(config.truth))
      problems.add({"--truth", 0}, "truth", fmt::format("{} does not exist", config.truth.string()));
  } else if (root["truth"].IsDefined()) {
    std::string given = text_field("truth", false);
    if (!given.empty()) {
      config.truth = resolve_relative(given, base);
      if (!is_file(config.truth))
        problems.add_at(root["truth"], "truth", fmt::format("{} does not exist", config.truth.string()));
    }
  } else if (!config.input.empty()) {
    auto beside = config.input.parent_path() / "truth.json";
    if (is_file(beside)) config.truth = beside;
  }

  YAML::Node stages = root["stages"];
  if (!stages.IsDefined()) {
    problems.add({file.string(), 0}, "stages", "missing; list the stages to run, e.g. load: {}");
  } else if (!stages.IsMap() || stages.size() == 0) {
    problems.add_at(stages, "stages", "expected a mapping of stage name to options, e.g. load: {format: auto}");
  } else {
    std::set<std::string> produced;
    for (auto it = stages.begin(); it != stages.end(); ++it) {
      const std::string name = it->first.Scalar();
      const StageDefinition* def = find_stage(name);
      if (!def) {
        problems.add_at(it->first, "stages." + name, unknown_key_message(name, stage_names(), "stage"));
        continue;
      }
      StageConfig stage;
      stage.definition = def;
      stage.location = problems.at(it->first);
      for (const auto& spec : def->options) stage.options.set(spec.key, spec.default_value);
      // A copy (a Node is a handle): yaml-cpp's iterator-> returns a proxy that dies with this statement, so a
      // reference to its `second` dangles (ASan: stack-use-after-scope, found by the pipeline config fuzzer).
      const YAML::Node body = it->second;
      if (body.IsMap()) {
        for (auto o = body.begin(); o != body.end(); ++o)
          apply_option(stage, o->first.Scalar(), o->second, problems.at(o->first), problems, base);
      } else if (!body.IsNull()) {
        problems.add_at(body, "stages." + name, "expected a mapping of options (or nothing for the defaults)");
      }
      for (const auto& need : def->consumes)
        if (!produced.count(need))
          problems.add(
              stage.location, "stages." + name,
              fmt::format("needs '{}', which no earlier stage produces; put a stage that makes it first", need));
      for (const auto& made : def->produces) produced.insert(made);
      config.stages.push_back(std::move(stage));
    }
  }
  for (const auto& s : overrides.sets) apply_set(config, s, problems);
  problems.throw_if_any();
  return config;
}

nlohmann::json PipelineConfig::resolved_json() const {
  nlohmann::json j;
  j["pipeline"] = name;
  j["input"] = input.string();
  j["truth"] = truth.string();
  nlohmann::json st = nlohmann::json::array();
  for (const auto& s : stages)
    st.push_back({{"stage", s.definition->name}, {"version", s.definition->version}, {"options", s.options.to_json()}});
  j["stages"] = st;
  return j;
}

std::string PipelineConfig::resolved_yaml() const {
  YAML::Emitter out;
  out << YAML::Comment("resolved by ivorybill: every option of every stage, defaults included");
  out << YAML::BeginMap;
  out << YAML::Key << "pipeline" << YAML::Value << name;
  if (!description.empty()) out << YAML::Key << "description" << YAML::Value << description;
  out << YAML::Key << "input" << YAML::Value << input.string();
  if (!truth.empty()) out << YAML::Key << "truth" << YAML::Value << truth.string();
  out << YAML::Key << "stages" << YAML::Value << YAML::BeginMap;
  for (const auto& s : stages) {
    out << YAML::Key << s.definition->name << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : s.options.entries()) {
      out << YAML::Key << k << YAML::Value;
      emit(out, v);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndMap << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string PipelineConfig::hash() const { return sha256_hex(resolved_json().dump()); }

}  // namespace ivorybill::pipeline
