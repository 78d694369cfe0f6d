#include "fem/patagium_materials.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text.h"

namespace ivorybill::fem {
namespace {

// What the file must say under `units` (white space aside): the units of every FEM model of ivorybill.
constexpr const char* kUnits = "mm, N, MPa";

const std::vector<std::string>& top_level_keys() {
  static const std::vector<std::string> keys{"units", "SKIN", "LIG_ELASTIC", "LIG_COLLAGEN"};
  return keys;
}

const std::vector<std::string>& material_keys() {
  static const std::vector<std::string> keys{"mu_mpa", "k_mpa", "source"};
  return keys;
}

std::string at_line(const YAML::Node& n) {
  return n.Mark().is_null() ? std::string() : fmt::format(" (line {})", n.Mark().line + 1);
}

[[noreturn]] void fail(const std::string& where, const std::string& path, const YAML::Node& at,
                       const std::string& problem) {
  throw InvalidInputError(fmt::format("{}: {}{}: {}", where, path, at_line(at), problem));
}

// Every key of `map` known and given once.
void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& where,
                const std::string& path) {
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (!it->first.IsScalar()) fail(where, path, it->first, "a key must be a plain word");
    const std::string key = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      const std::string near = nearest_word(key, allowed);
      fail(where, path, it->first,
           fmt::format("unknown key '{}'{}; known: {}", key,
                       near.empty() ? "" : fmt::format(" (did you mean {}?)", near), join_alternatives(allowed, ", ")));
    }
    if (!seen.insert(key).second) fail(where, path, it->first, fmt::format("'{}' is given twice; keep one", key));
  }
}

// A number as a user writes it: "0.2", "10", "1e-3", "+5" (not "0x1A", "12abc", ".inf" or ""); errc::
// result_out_of_range for one beyond double's range, errc::invalid_argument for anything else.
std::errc parse_plain_double(std::string s, double& out) {
  if (!s.empty() && s.front() == '+') s.erase(0, 1);
  if (s.empty()) return std::errc::invalid_argument;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec == std::errc() && end != s.data() + s.size()) return std::errc::invalid_argument;
  return ec;
}

// A modulus in MPa: present, a plain number, finite and > 0.
double modulus(const YAML::Node& material, const std::string& where, const std::string& name, const char* field,
               const char* what) {
  const std::string path = name + "." + field;
  const YAML::Node node = material[field];
  if (!node) fail(where, name, material, fmt::format("{} ({}, MPa) is missing", field, what));
  if (!node.IsScalar()) fail(where, path, node, fmt::format("expected the {} in MPa, a number", what));
  double value = 0.0;
  const std::errc parsed = parse_plain_double(node.Scalar(), value);
  if (parsed == std::errc::result_out_of_range)
    fail(where, path, node, fmt::format("{} = {} is beyond a double's range", field, node.Scalar()));
  if (parsed != std::errc())
    fail(where, path, node, fmt::format("'{}' is not a number; expected the {} in MPa", node.Scalar(), what));
  if (!std::isfinite(value) || !(value > 0.0))
    fail(where, path, node, fmt::format("{} = {}: the {} must be a finite number > 0 MPa", field, node.Scalar(), what));
  return value;
}

NeoHookean material(const YAML::Node& root, const std::string& where, const std::string& name) {
  const YAML::Node node = root[name];
  if (!node)
    fail(where, "top level", root,
         fmt::format("material {} is missing; the file gives each of SKIN, LIG_ELASTIC and LIG_COLLAGEN", name));
  if (!node.IsMap()) fail(where, name, node, "expected a map of mu_mpa, k_mpa and source");
  check_keys(node, material_keys(), where, name);
  const double mu = modulus(node, where, name, "mu_mpa", "shear modulus");
  const double k = modulus(node, where, name, "k_mpa", "bulk modulus");
  const YAML::Node source = node["source"];
  if (!source) fail(where, name, node, "source is missing; say where the values come from ([Q] quoted, [E] estimate)");
  if (!source.IsScalar() || source.Scalar().empty())
    fail(where, name + ".source", source, "expected a text saying where the values come from");
  // The law's constants; a modulus so small or so large that they leave double's range is refused too.
  NeoHookean m{name, mu / 2.0, 2.0 / k, source.Scalar()};
  if (!(m.c10_mpa > 0.0) || !std::isfinite(m.d1_per_mpa) || !(m.d1_per_mpa > 0.0))
    fail(where, name, node,
         fmt::format("mu_mpa = {:g} and k_mpa = {:g} give C10 = {:g} MPa and D1 = {:g} /MPa, out of a double's range",
                     mu, k, m.c10_mpa, m.d1_per_mpa));
  return m;
}

}  // namespace

PatagiumMaterials patagium_materials_from_yaml(const std::string& text, const std::string& where) {
  // The sources end up in JSON (metrics, manifests), which takes UTF-8 only.
  try {
    (void)nlohmann::json(text).dump();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInputError(fmt::format("{}: the file is not UTF-8 text ({})", where, e.what()));
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InvalidInputError(fmt::format("{}: not valid YAML: {}", where, e.what()));
  }
  if (!root.IsMap())
    throw InvalidInputError(fmt::format("{}: expected a map of units, SKIN, LIG_ELASTIC and LIG_COLLAGEN", where));
  check_keys(root, top_level_keys(), where, "top level");
  const YAML::Node units = root["units"];
  if (!units) fail(where, "top level", root, fmt::format("units is missing; write units: {}", kUnits));
  std::string said = units.IsScalar() ? units.Scalar() : std::string("?");
  said.erase(std::remove_if(said.begin(), said.end(), [](unsigned char c) { return std::isspace(c); }), said.end());
  if (said != "mm,N,MPa")
    fail(where, "units", units,
         fmt::format("'{}': the moduli must be given in {} (the FEM models' units)",
                     units.IsScalar() ? units.Scalar() : "?", kUnits));
  PatagiumMaterials m;
  m.skin = material(root, where, "SKIN");
  m.ligament_elastic = material(root, where, "LIG_ELASTIC");
  m.ligament_collagen = material(root, where, "LIG_COLLAGEN");
  return m;
}

PatagiumMaterials read_patagium_materials(const std::filesystem::path& file) {
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
  if (ec) throw IOError(fmt::format("{}: cannot be read: {}", file.string(), ec.message()));
  if (bytes > kMaxMaterialsFileBytes)
    throw InvalidInputError(fmt::format("{}: {} bytes; a materials file may have at most {} bytes", file.string(),
                                        bytes, kMaxMaterialsFileBytes));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IOError(fmt::format("{}: cannot be read", file.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return patagium_materials_from_yaml(text.str(), file.string());
}

}  // namespace ivorybill::fem
