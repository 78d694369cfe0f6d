#include "io/slicer_markups.h"

#include <charconv>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ivorybill::io {
namespace {

bool ends_with(const std::string& s, std::string_view tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

// true for RAS, false for LPS; `where` names the file and field for the error.
bool parse_system_is_ras(std::string_view value, const std::string& where) {
  const std::string v = lower(std::string(trim(value)));
  if (v == "ras" || v == "0") return true;
  if (v == "lps" || v == "1") return false;
  throw InvalidInputError(fmt::format("{}: coordinate system '{}' is not one of LPS, RAS (or 0 = RAS, 1 = LPS)", where,
                                      std::string(trim(value))));
}

glm::dvec3 to_lps(glm::dvec3 p, bool ras) { return ras ? glm::dvec3(-p.x, -p.y, p.z) : p; }

double parse_number(std::string_view text, const std::string& where) {
  const std::string_view t = trim(text);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v))
    throw InvalidInputError(fmt::format("{}: '{}' is not a finite number", where, std::string(t)));
  return v;
}

}  // namespace

std::vector<MarkupPoint> parse_mrk_json(std::string_view text, const std::string& name) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number like 1e999
    throw InvalidInputError(fmt::format("{}: not valid JSON ({})", name, e.what()));
  }
  if (!doc.is_object() || !doc.contains("markups") || !doc["markups"].is_array())
    throw InvalidInputError(fmt::format("{}: no \"markups\" array (not a Slicer .mrk.json markups file)", name));
  std::vector<MarkupPoint> out;
  const auto& markups = doc["markups"];
  for (std::size_t m = 0; m < markups.size(); ++m) {
    const auto& mk = markups[m];
    const std::string field = fmt::format("markups[{}]", m);
    bool ras = false;  // Slicer writes the field always; LPS is what 5.x writes by default
    if (mk.contains("coordinateSystem")) {
      if (!mk["coordinateSystem"].is_string())
        throw InvalidInputError(
            fmt::format("{}: {}.coordinateSystem is {}, not a string", name, field, mk["coordinateSystem"].dump()));
      ras = parse_system_is_ras(mk["coordinateSystem"].get<std::string>(), name + ": " + field + ".coordinateSystem");
    }
    if (!mk.contains("controlPoints")) continue;  // an empty list (e.g. a curve with no points yet)
    const auto& cps = mk["controlPoints"];
    if (!cps.is_array()) throw InvalidInputError(fmt::format("{}: {}.controlPoints is not an array", name, field));
    for (std::size_t i = 0; i < cps.size(); ++i) {
      const std::string pf = fmt::format("{}.controlPoints[{}]", field, i);
      const auto& cp = cps[i];
      if (!cp.is_object() || !cp.contains("position"))
        throw InvalidInputError(fmt::format("{}: {} has no \"position\"", name, pf));
      const auto& pos = cp["position"];
      if (!pos.is_array() || pos.size() != 3)
        throw InvalidInputError(fmt::format("{}: {}.position is {}, not [x, y, z]", name, pf, pos.dump()));
      glm::dvec3 p;
      for (int a = 0; a < 3; ++a) {
        if (!pos[a].is_number() || !std::isfinite(pos[a].get<double>()))
          throw InvalidInputError(
              fmt::format("{}: {}.position[{}] is {}, not a finite number", name, pf, a, pos[a].dump()));
        p[a] = pos[a].get<double>();
      }
      MarkupPoint mp;
      mp.position = to_lps(p, ras);
      if (cp.contains("label") && cp["label"].is_string()) mp.label = cp["label"].get<std::string>();
      out.push_back(std::move(mp));
    }
  }
  if (out.empty()) throw InvalidInputError(fmt::format("{}: the markups hold no control points", name));
  return out;
}

std::vector<MarkupPoint> parse_fcsv(std::string_view text, const std::string& name) {
  std::vector<MarkupPoint> out;
  bool ras = true;  // Slicer's default when the header does not say
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim(line).empty()) continue;
    const std::string where = fmt::format("{}:{}", name, line_no);
    if (trim(line).front() == '#') {
      std::string_view h = trim(line.substr(line.find('#') + 1));
      const std::string_view key = "CoordinateSystem";
      if (h.substr(0, key.size()) == key) {
        std::string_view rest = trim(h.substr(key.size()));
        if (rest.empty() || rest.front() != '=')
          throw InvalidInputError(fmt::format("{}: header '{}' lacks '='", where, std::string(trim(line))));
        ras = parse_system_is_ras(rest.substr(1), where + ": CoordinateSystem");
      }
      continue;
    }
    std::vector<std::string_view> cols;
    std::size_t c = 0;
    while (true) {
      const std::size_t comma = line.find(',', c);
      cols.push_back(line.substr(c, comma == std::string_view::npos ? std::string_view::npos : comma - c));
      if (comma == std::string_view::npos) break;
      c = comma + 1;
    }
    if (cols.size() < 4)
      throw InvalidInputError(fmt::format("{}: {} column(s) '{}'; a point needs id,x,y,z[,...,label]", where,
                                          cols.size(), std::string(line)));
    glm::dvec3 p;
    static const char* axis[] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) p[a] = parse_number(cols[1 + a], fmt::format("{}: column {}", where, axis[a]));
    MarkupPoint mp;
    mp.position = to_lps(p, ras);
    if (cols.size() > 11) mp.label = std::string(trim(cols[11]));
    out.push_back(std::move(mp));
  }
  if (out.empty()) throw InvalidInputError(fmt::format("{}: no points (every line is a comment or empty)", name));
  return out;
}

std::vector<MarkupPoint> read_slicer_markups(const std::filesystem::path& file) {
  const std::string n = lower(file.filename().string());
  const std::string text = read_file(file);
  if (ends_with(n, ".json")) return parse_mrk_json(text, file.string());
  if (ends_with(n, ".fcsv")) return parse_fcsv(text, file.string());
  throw InvalidInputError(
      fmt::format("{}: not a Slicer markups file (expected a name ending in .mrk.json or .fcsv)", file.string()));
}

std::string format_mrk_json(const std::vector<MarkupPoint>& points, const std::string& list_name) {
  nlohmann::json cps = nlohmann::json::array();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    cps.push_back({{"id", std::to_string(i + 1)},
                   {"label", p.label},
                   {"description", ""},
                   {"associatedNodeID", ""},
                   {"position", {p.position.x, p.position.y, p.position.z}},
                   {"orientation", {-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0}},
                   {"selected", true},
                   {"locked", true},
                   {"visibility", true},
                   {"positionStatus", "defined"}});
  }
  nlohmann::json doc = {
      {"@schema",
       "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/"
       "markups-schema-v1.0.3.json#"},
      {"markups",
       {{{"type", "Fiducial"},
         {"coordinateSystem", "LPS"},
         {"coordinateUnits", "mm"},
         {"locked", true},
         {"fixedNumberOfControlPoints", false},
         {"labelFormat", "%N-%d"},
         {"lastUsedControlPointNumber", static_cast<int>(points.size())},
         {"name", list_name},
         {"controlPoints", cps}}}}};
  return doc.dump(4) + "\n";
}

void write_mrk_json(const std::filesystem::path& file, const std::vector<MarkupPoint>& points,
                    const std::string& list_name) {
  write_file_atomic(file, format_mrk_json(points, list_name));
}

}  // namespace ivorybill::io
