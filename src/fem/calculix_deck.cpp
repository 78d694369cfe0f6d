#include "fem/calculix_deck.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::fem {
namespace {

// fmt's "{}" writes the shortest text that reads back as the same double, so the deck loses nothing.
std::string num(double v) { return fmt::format("{}", v); }

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

// CalculiX set and material names: at most 80 characters (User's Manual 2.20, section 7, "*NSET": "set names
// ... not exceed 80 characters"); commas and '=' separate parameters, '*' starts a keyword, and ccx strips
// blanks, so none of them may be part of a name.
void check_name(const std::string& what, const std::string& name, std::set<std::string>& seen) {
  const bool bad_char = std::any_of(name.begin(), name.end(), [](unsigned char c) {
    return c == ',' || c == '*' || c == '=' || std::isspace(c) || !std::isprint(c);
  });
  if (name.empty() || name.size() > 80 || bad_char)
    throw InvalidInputError(fmt::format(
        "CalculiX deck: {} '{}' cannot be written: a name must have 1 to 80 printable characters without ',', '*', "
        "'=' or blanks",
        what, name));
  if (!seen.insert(upper(name)).second)
    throw InvalidInputError(fmt::format(
        "CalculiX deck: {} '{}' equals another name of its kind up to case; CalculiX upper-cases names", what, name));
}

void check_options(const CalculixOptions& o) {
  if (o.heading.find('\n') != std::string::npos || o.heading.find('\r') != std::string::npos)
    throw ConfigError("CalculiX options: heading must be one line");
  if (o.max_increments < 1)
    throw ConfigError(fmt::format("CalculiX options: max_increments is {}; it must be >= 1", o.max_increments));
  if (!(o.min_increment > 0.0) || !(o.min_increment <= o.initial_increment) ||
      !(o.initial_increment <= o.max_increment) || !(o.max_increment <= 1.0))
    throw ConfigError(fmt::format(
        "CalculiX options: increments min {} <= initial {} <= max {} <= 1 (the step's period) must hold, all > 0",
        o.min_increment, o.initial_increment, o.max_increment));
  if (!(o.residual_ratio > 0.0) || !(o.correction_ratio > 0.0) || !std::isfinite(o.residual_ratio) ||
      !std::isfinite(o.correction_ratio))
    throw ConfigError(fmt::format("CalculiX options: residual_ratio {} and correction_ratio {} must be > 0",
                                  o.residual_ratio, o.correction_ratio));
}

}  // namespace

std::string calculix_deck(const FemModel& m, const CalculixOptions& o) {
  validate(m);
  check_options(o);
  std::set<std::string> element_set_names, node_set_names{"NALL"}, material_names;
  for (const ElementSet& s : m.element_sets) check_name("element set", s.name, element_set_names);
  for (const NodeSet& s : m.node_sets) check_name("node set", s.name, node_set_names);
  for (const NeoHookean& mat : m.materials) check_name("material", mat.name, material_names);
  std::map<std::string, const NodeSet*> node_set;
  for (const NodeSet& s : m.node_sets) node_set[s.name] = &s;

  std::string d;
  d.reserve(64 * (m.nodes.size() + m.tets.size()) + 4096);
  // *HEADING: the next line is the title (manual 7, "*HEADING").
  d += "*HEADING\n" + o.heading + "\n";
  // *NODE: "node number, x, y, z" (manual 7, "*NODE"); NSET collects every node for the printed output.
  d += "*NODE, NSET=NALL\n";
  for (std::size_t i = 0; i < m.nodes.size(); ++i)
    d += fmt::format("{}, {}, {}, {}\n", i + 1, num(m.nodes[i].x), num(m.nodes[i].y), num(m.nodes[i].z));
  // *ELEMENT, TYPE=C3D4: "element number, node 1..4" with node 4 on the side of face 1-2-3 its normal points
  // to, i.e. a positive signed volume, the order Tet4 keeps (manual 6.2.3, "C3D4"; ccx's shape4tet).
  for (const ElementSet& s : m.element_sets) {
    d += fmt::format("*ELEMENT, TYPE=C3D4, ELSET={}\n", s.name);
    for (std::int32_t e : s.elements) {
      const Tet4& t = m.tets[static_cast<std::size_t>(e)];
      d += fmt::format("{}, {}, {}, {}, {}\n", e + 1, t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1);
    }
  }
  // *NSET: node numbers, at most 16 a line (manual 7, "*NSET").
  for (const NodeSet& s : m.node_sets) {
    d += fmt::format("*NSET, NSET={}\n", s.name);
    for (std::size_t i = 0; i < s.nodes.size(); ++i)
      d += fmt::format("{}{}", s.nodes[i] + 1, (i + 1) % 8 == 0 || i + 1 == s.nodes.size() ? "\n" : ", ");
  }
  // *MATERIAL + *HYPERELASTIC, NEO HOOKE: the data line is "C10, D1" (manual 7, "*HYPERELASTIC";
  // U = C10 (I1bar - 3) + (J - 1)^2 / D1).
  for (const NeoHookean& mat : m.materials)
    d += fmt::format("*MATERIAL, NAME={}\n*HYPERELASTIC, NEO HOOKE\n{}, {}\n", mat.name, num(mat.c10_mpa),
                     num(mat.d1_per_mpa));
  // *SOLID SECTION ties an element set to its material (manual 7, "*SOLID SECTION").
  for (const ElementSet& s : m.element_sets)
    d += fmt::format("*SOLID SECTION, ELSET={}, MATERIAL={}\n", s.name, s.material);

  for (std::size_t k = 0; k < m.steps.size(); ++k) {
    const LoadStep& step = m.steps[k];
    // *STEP, NLGEOM: geometrically nonlinear; INC: the increment budget (manual 7, "*STEP").
    std::string title = step.name;
    std::replace_if(
        title.begin(), title.end(), [](unsigned char c) { return !std::isprint(c); }, ' ');
    d += fmt::format("** step {}: {}\n*STEP, NLGEOM, INC={}\n", k + 1, title, o.max_increments);
    // *STATIC: "initial increment, time period, minimum, maximum increment" (manual 7, "*STATIC").
    d += fmt::format("*STATIC\n{}, 1, {}, {}\n", num(o.initial_increment), num(o.min_increment), num(o.max_increment));
    // *CONTROLS, PARAMETERS=FIELD: the first two entries are R_n and C_n (manual 7, "*CONTROLS").
    d += fmt::format("*CONTROLS, PARAMETERS=FIELD\n{}, {}\n", num(o.residual_ratio), num(o.correction_ratio));
    // *BOUNDARY: "node, first dof, last dof, value"; in a step the value is the displacement reached at the
    // step's end, ramped from the previous one (manual 7, "*BOUNDARY"). OP=NEW from the second step on drops
    // the previous step's conditions, so a node set a step does not list is free, as LoadStep says.
    if (k > 0 || !step.displacement_mm.empty()) {
      d += k == 0 ? "*BOUNDARY\n" : "*BOUNDARY, OP=NEW\n";
      for (const auto& [name, u] : step.displacement_mm) {
        const std::array<bool, 3> mask = m.components_of(name);
        const NodeSet& s = *node_set.at(name);
        for (std::size_t i = 0; i < s.nodes.size(); ++i)
          for (int c = 0; c < 3; ++c)
            if (mask[static_cast<std::size_t>(c)])
              d += fmt::format("{}, {}, {}, {}\n", s.nodes[i] + 1, c + 1, c + 1, num(u[i][c]));
      }
    }
    // *NODE PRINT: U (displacements) and RF (reaction forces) of every node to job.dat (manual 7,
    // "*NODE PRINT"), the blocks parse_calculix_dat reads.
    d += "*NODE PRINT, NSET=NALL\nU, RF\n*END STEP\n";
  }
  return d;
}

}  // namespace ivorybill::fem
