// The CalculiX deck's text: its keywords in order, 1-based ids, the elements' node order, node sets, the
// material line, round-trip numbers, one *BOUNDARY line per prescribed node and component, OP=NEW from the
// second step on; and the names and options it refuses.
#include "fem/calculix_deck.h"

#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "tet_box.h"

namespace ivorybill::fem {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

FemModel one_cube() {
  // 0.1 + 0.2 = 0.30000000000000004: the length must survive the deck digit for digit.
  FemModel m = testing::tet_box({0.1 + 0.2, 1, 1}, {1, 1, 1}, {"SKIN", 0.5, 0.02, "[E] test"});
  m.node_sets = {testing::nodes_where(m, "XMIN", 0, 0.0), testing::nodes_where(m, "XMAX", 0, m.nodes[1].x)};
  m.steps = {{"pull",
              {{"XMIN", std::vector<glm::dvec3>(4, glm::dvec3(0))},
               {"XMAX", std::vector<glm::dvec3>(4, glm::dvec3(0.5, 0, 0))}}},
             {"release", {{"XMIN", std::vector<glm::dvec3>(4, glm::dvec3(0))}}}};
  return m;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::string error_of(const FemModel& m, const CalculixOptions& o = {}) {
  try {
    calculix_deck(m, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "none";
}

TEST(CalculixDeck, WritesTheKeywordsInOrderWithOneBasedIds) {
  FemModel m = one_cube();
  CalculixOptions o;
  o.heading = "cube";
  o.max_increments = 50;
  m.prescribed_components["XMAX"] = {true, false, false};
  const std::string deck = calculix_deck(m, o);
  const std::vector<std::string> keywords = {"*HEADING",
                                             "*NODE, NSET=NALL",
                                             "*ELEMENT, TYPE=C3D4, ELSET=BOX",
                                             "*NSET, NSET=XMIN",
                                             "*NSET, NSET=XMAX",
                                             "*MATERIAL, NAME=SKIN",
                                             "*HYPERELASTIC, NEO HOOKE",
                                             "*SOLID SECTION, ELSET=BOX, MATERIAL=SKIN",
                                             "*STEP, NLGEOM, INC=50",
                                             "*STATIC",
                                             "*CONTROLS, PARAMETERS=FIELD",
                                             "*BOUNDARY",
                                             "*NODE PRINT, NSET=NALL",
                                             "*END STEP",
                                             "*STEP, NLGEOM, INC=50",
                                             "*BOUNDARY, OP=NEW",
                                             "*END STEP"};
  const std::string text = "\n" + deck;
  std::size_t at = 0;
  for (const std::string& k : keywords) {
    const std::size_t p = text.find("\n" + k + "\n", at);
    ASSERT_NE(p, std::string::npos) << k << " missing after offset " << at << " in\n" << deck;
    at = p + 1;
  }
  EXPECT_THAT(deck, HasSubstr("*HEADING\ncube\n"));
  EXPECT_THAT(deck, HasSubstr("\n1, 0, 0, 0\n"));
  EXPECT_THAT(deck, HasSubstr("\n8, 0.30000000000000004, 1, 1\n"));  // node 7 (0-based), round-trip digits
  EXPECT_THAT(deck, HasSubstr("\n2, 0.30000000000000004, 0, 0\n"));
  // Kuhn's first tetrahedron (path x, y, z): nodes 0, 1, 3, 7 (0-based), positive as written.
  EXPECT_THAT(deck, HasSubstr("\n1, 1, 2, 4, 8\n"));
  EXPECT_EQ(count(deck, ", 1, 2, 4, 8\n") + count(deck, ", 1, 2, 6, 8\n") + count(deck, ", 1, 3, 4, 8\n") +
                count(deck, ", 1, 3, 7, 8\n") + count(deck, ", 1, 5, 6, 8\n") + count(deck, ", 1, 5, 7, 8\n") +
                count(deck, ", 1, 4, 2, 8\n") + count(deck, ", 1, 6, 2, 8\n") + count(deck, ", 1, 4, 3, 8\n") +
                count(deck, ", 1, 7, 3, 8\n") + count(deck, ", 1, 6, 5, 8\n") + count(deck, ", 1, 7, 5, 8\n"),
            6u);
  EXPECT_THAT(deck, HasSubstr("*NSET, NSET=XMIN\n1, 3, 5, 7\n"));
  EXPECT_THAT(deck, HasSubstr("*NSET, NSET=XMAX\n2, 4, 6, 8\n"));
  EXPECT_THAT(deck, HasSubstr("*HYPERELASTIC, NEO HOOKE\n0.5, 0.02\n"));
  EXPECT_THAT(deck, HasSubstr("*STATIC\n0.1, 1, 1e-06, 0.25\n"));
  EXPECT_THAT(deck, HasSubstr("*CONTROLS, PARAMETERS=FIELD\n1e-06, 1e-06\n"));
  EXPECT_THAT(deck, HasSubstr("*NODE PRINT, NSET=NALL\nU, RF\n*END STEP\n"));
  // Step 1: XMIN all three components (4 nodes x 3) and XMAX x only (4); step 2: XMIN again (12).
  EXPECT_THAT(deck, HasSubstr("\n2, 1, 1, 0.5\n"));
  EXPECT_THAT(deck, Not(HasSubstr("\n2, 2, 2, 0\n")));
  EXPECT_THAT(deck, HasSubstr("\n1, 3, 3, 0\n"));
  std::size_t boundary_lines = 0;
  for (const std::string& l : lines_of(deck))
    if (l.size() > 6 && std::count(l.begin(), l.end(), ',') == 3 && l.find(", 1, 1, ") != std::string::npos)
      ++boundary_lines;
  EXPECT_EQ(boundary_lines, 4u + 4u + 4u);  // dof-1 lines: XMIN and XMAX in step 1, XMIN in step 2
  EXPECT_EQ(count(deck, "*STEP"), 2u);
}

TEST(CalculixDeck, RefusesNamesCalculixCannotReadAndBadOptions) {
  FemModel m = one_cube();
  EXPECT_EQ(error_of(m), "none");
  FemModel bad = m;
  bad.node_sets[0].name = "X MIN";
  bad.steps.clear();
  EXPECT_THAT(error_of(bad), HasSubstr("node set 'X MIN' cannot be written"));
  bad = m;
  bad.node_sets.push_back({"nall", {0}});
  EXPECT_THAT(error_of(bad), HasSubstr("node set 'nall' equals another name"));
  bad = m;
  bad.node_sets.push_back({"xmin", {0}});
  EXPECT_THAT(error_of(bad), HasSubstr("'xmin' equals another name"));
  bad = m;
  bad.materials[0].name = bad.element_sets[0].material = std::string(81, 'M');
  EXPECT_THAT(error_of(bad), HasSubstr("1 to 80 printable characters"));
  bad = m;
  std::swap(bad.tets[2][0], bad.tets[2][1]);
  EXPECT_THAT(error_of(bad), HasSubstr("tetrahedron 2 has signed volume"));
  CalculixOptions o;
  o.min_increment = 0.5;
  EXPECT_THAT(error_of(m, o), HasSubstr("increments min 0.5 <= initial 0.1"));
  o = {};
  bad = m;
  bad.prescribed_components["TIP"] = {true, true, true};
  EXPECT_THAT(error_of(bad, o), HasSubstr("node set 'TIP', which is not defined"));
  o.max_increments = 0;
  EXPECT_THAT(error_of(m, o), HasSubstr("max_increments is 0"));
}

}  // namespace
}  // namespace ivorybill::fem
