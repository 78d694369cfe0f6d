#include "fem/calculix_results.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::fem {
namespace {

// Largest |time| a results block may give; step numbers (the time's ceiling) stay far inside an int.
constexpr double max_step_time = 1e9;

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

// A Fortran E-format number; with a three-digit exponent Fortran drops the 'E' ("0.123456-100"), so a sign
// right after the mantissa starts the exponent.
bool parse_real(const std::string& t, double& v) {
  if (t.empty()) return false;
  const char* begin = t.c_str();
  char* end = nullptr;
  v = std::strtod(begin, &end);
  if (end == begin) return false;
  if (*end == '+' || *end == '-') {
    char* exp_end = nullptr;
    const long e = std::strtol(end, &exp_end, 10);
    if (exp_end == end || *exp_end != '\0') return false;
    v *= std::pow(10.0, static_cast<double>(e));
    return std::isfinite(v);
  }
  return *end == '\0' && std::isfinite(v);
}

struct Block {
  bool displacement = false;  // else reaction forces
  double time = 0.0;
  std::size_t header_line = 0;  // 1-based
  std::vector<std::pair<long, glm::dvec3>> rows;
};

}  // namespace

const CalculixFrame& CalculixResults::end_of_step(int step) const {
  for (auto it = frames.rbegin(); it != frames.rend(); ++it)
    if (it->step == step) return *it;
  throw InvalidInputError(fmt::format("CalculiX results: step {} printed no results", step));
}

CalculixResults parse_calculix_dat(const std::string& text, const std::string& source) {
  // "displacements (vx,vy,vz) for set NALL and time  0.1000000E+01" (ccx 2.20's printoutnode).
  static const std::regex header(R"(^([A-Za-z][A-Za-z .]*?)\s*\(([^)]*)\)\s+for set\s+(\S+)\s+and time\s+(\S+)$)");
  std::vector<Block> blocks;
  bool in_nall_block = false;  // rows after a header of another set or quantity are skipped
  std::istringstream in(text);
  std::string raw;
  std::size_t line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty()) continue;
    if (std::isalpha(static_cast<unsigned char>(line[0]))) {
      in_nall_block = false;
      std::smatch m;
      if (!std::regex_match(line, m, header)) continue;  // another kind of output (e.g. "total force ...")
      const std::string kind = m[1].str();
      if (m[3].str() != "NALL" || (kind != "displacements" && kind != "forces")) continue;
      Block b;
      b.displacement = kind == "displacements";
      b.header_line = line_no;
      if (!parse_real(m[4].str(), b.time))
        throw InvalidInputError(fmt::format("{} line {}: the time '{}' of the {} block is not a number", source,
                                            line_no, m[4].str(), kind));
      // The step number is the time's ceiling, an int: a time past any step count is a damaged file.
      if (!(std::abs(b.time) <= max_step_time))
        throw InvalidInputError(fmt::format("{} line {}: the time {} of the {} block is out of range (|time| <= {:g})",
                                            source, line_no, b.time, kind, max_step_time));
      blocks.push_back(std::move(b));
      in_nall_block = true;
      continue;
    }
    if (!in_nall_block) continue;
    Block& b = blocks.back();
    std::istringstream row(line);
    std::string id_text, v[3], extra;
    row >> id_text >> v[0] >> v[1] >> v[2];
    const bool has_extra = static_cast<bool>(row >> extra);
    char* id_end = nullptr;
    const long id = std::strtol(id_text.c_str(), &id_end, 10);
    glm::dvec3 value(0.0);
    bool ok = !id_text.empty() && *id_end == '\0' && !has_extra;
    for (int c = 0; c < 3 && ok; ++c) ok = parse_real(v[c], value[c]);
    if (!ok)
      throw InvalidInputError(fmt::format(
          "{} line {}: expected 'node {}' with finite numbers in the {} block of time {}, got '{}'", source, line_no,
          b.displacement ? "vx vy vz" : "fx fy fz", b.displacement ? "displacements" : "forces", b.time, line));
    b.rows.emplace_back(id, value);
  }
  if (std::none_of(blocks.begin(), blocks.end(), [](const Block& b) { return b.displacement; }))
    throw InvalidInputError(
        fmt::format("{}: no 'displacements (vx,vy,vz) for set NALL' block: CalculiX stopped before its first converged "
                    "increment (look for *ERROR in its output)",
                    source));

  CalculixResults results;
  std::size_t node_count = 0;
  for (const Block& b : blocks) {
    const char* kind = b.displacement ? "displacements" : "forces";
    if (b.rows.empty())
      throw InvalidInputError(
          fmt::format("{} line {}: the {} block of time {} has no rows", source, b.header_line, kind, b.time));
    if (node_count == 0) node_count = b.rows.size();
    if (b.rows.size() != node_count)
      throw InvalidInputError(fmt::format("{} line {}: the {} block of time {} has {} nodes where the first had {}",
                                          source, b.header_line, kind, b.time, b.rows.size(), node_count));
    std::vector<glm::dvec3> values(node_count);
    std::vector<char> seen(node_count, 0);
    for (const auto& [id, value] : b.rows) {
      if (id < 1 || static_cast<std::size_t>(id) > node_count || seen[static_cast<std::size_t>(id - 1)])
        throw InvalidInputError(
            fmt::format("{} line {}: the {} block of time {} lists node {}: out of 1..{} or repeated", source,
                        b.header_line, kind, b.time, id, node_count));
      seen[static_cast<std::size_t>(id - 1)] = 1;
      values[static_cast<std::size_t>(id - 1)] = value;
    }
    if (results.frames.empty() || results.frames.back().time != b.time ||
        !(b.displacement ? results.frames.back().displacement_mm : results.frames.back().reaction_force_n).empty()) {
      CalculixFrame f;
      f.time = b.time;
      // ccx prints the time with 7 digits, so the end of step k reads k exactly; round before taking the ceiling.
      f.step = static_cast<int>(std::ceil(b.time - 1e-6));
      if (!results.frames.empty() && b.time < results.frames.back().time)
        throw InvalidInputError(fmt::format("{} line {}: time {} follows time {}", source, b.header_line, b.time,
                                            results.frames.back().time));
      results.frames.push_back(std::move(f));
    }
    (b.displacement ? results.frames.back().displacement_mm : results.frames.back().reaction_force_n) =
        std::move(values);
  }
  return results;
}

}  // namespace ivorybill::fem
