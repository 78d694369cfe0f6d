// CalculiX (ccx) solves the exported decks and its job.dat is read back, against closed-form neo-Hookean
// answers: (1) a large-strain patch test, every node moved by F = diag(1.5, 1, 1): the reaction forces on
// the face x = 1 sum to sigma11 * (deformed area 1); (2) a free uniaxial stretch by 1.5: the lateral stretch s
// solves sigma22 = 0. C3D4 reproduces a homogeneous deformation exactly, so only ccx's convergence tolerance
// and its 7 printed digits separate it from the formulas. Skipped, with the reason, when ccx is not on PATH.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/error.h"
#include "displacement_difference.h"
#include "fem/calculix_deck.h"
#include "fem/calculix_results.h"
#include "fem/static_solver.h"
#include "support/test_support.h"
#include "tet_box.h"

namespace ivorybill::fem {
namespace {

constexpr double kMu = 1.0;    // MPa; C10 = mu / 2
constexpr double kBulk = 100;  // MPa; K = 100 mu, D1 = 2 / K: nearly incompressible, as soft tissue
constexpr double kStretch = 1.5;

const NeoHookean kMaterial{"RUBBER", kMu / 2.0, 2.0 / kBulk, "[E] test material"};

bool have_ccx() { return ivorybill::testing::run_command("command -v ccx").exit_code == 0; }

// Writes job.inp, runs `ccx -i job` in a scratch folder and reads job.dat; any *ERROR, a non-zero exit or a
// job.dat without the blocks fails the test with ccx's output.
CalculixResults solve(const std::string& deck) {
  ivorybill::testing::ScratchDir dir;
  ivorybill::testing::write_text(dir / "job.inp", deck);
  const auto run = ivorybill::testing::run_command("cd '" + dir.path().string() + "' && OMP_NUM_THREADS=1 ccx -i job");
  if (run.exit_code != 0 || run.output.find("*ERROR") != std::string::npos)
    throw std::runtime_error("ccx failed (exit " + std::to_string(run.exit_code) + "):\n" + run.output);
  std::string dat;
  if (FILE* f = std::fopen((dir / "job.dat").c_str(), "rb")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) dat.append(buf, n);
    std::fclose(f);
  }
  try {
    return parse_calculix_dat(dat, (dir / "job.dat").string());
  } catch (const InvalidInputError& e) {
    throw std::runtime_error(std::string(e.what()) + "\nccx's output:\n" + run.output);
  }
}

glm::dvec3 force_on(const CalculixFrame& f, const NodeSet& s) {
  glm::dvec3 sum(0.0);
  for (std::int32_t n : s.nodes) sum += f.reaction_force_n[static_cast<std::size_t>(n)];
  return sum;
}

TEST(CalculixRun, LargeStrainPatchTestMatchesTheNeoHookeanStress) {
  if (!have_ccx()) GTEST_SKIP() << "ccx (CalculiX, Debian package calculix-ccx) is not on PATH";
  FemModel m = testing::tet_box({1, 1, 1}, {2, 2, 2}, kMaterial);
  NodeSet all{"ALL", {}};
  for (std::size_t n = 0; n < m.nodes.size(); ++n) all.nodes.push_back(static_cast<std::int32_t>(n));
  const NodeSet face = testing::nodes_where(m, "XMAX", 0, 1.0);
  m.node_sets = {all, face};
  std::vector<glm::dvec3> u;
  for (const glm::dvec3& x : m.nodes) u.push_back({(kStretch - 1.0) * x.x, 0.0, 0.0});  // (F - I) X
  m.steps = {{"stretch", {{"ALL", u}}}};

  CalculixResults r;
  try {
    r = solve(calculix_deck(m));
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const CalculixFrame& end = r.end_of_step(1);
  ASSERT_EQ(end.displacement_mm.size(), m.nodes.size());
  ASSERT_EQ(end.reaction_force_n.size(), m.nodes.size());
  EXPECT_DOUBLE_EQ(end.time, 1.0);
  double worst_u = 0.0;
  for (std::size_t n = 0; n < m.nodes.size(); ++n)
    worst_u = std::max(worst_u, glm::length(end.displacement_mm[n] - u[n]));
  // Cauchy stress of ccx's NEO HOOKE, sigma = (mu / J) dev(bbar) + K (J - 1) I with bbar = J^(-2/3) F F^T, for
  // F = diag(lambda, 1, 1), J = lambda.
  const double l = kStretch;
  const double sigma11 = 2.0 * kMu / 3.0 * std::pow(l, -5.0 / 3.0) * (l * l - 1.0) + kBulk * (l - 1.0);
  const glm::dvec3 f = force_on(end, face);
  std::printf(
      "patch test: ccx face force (%.7g, %.3g, %.3g) N, analytic sigma11 * area %.7g N, relative error %.2e; "
      "largest displacement error %.2e mm; %zu increments printed\n",
      f.x, f.y, f.z, sigma11, std::abs(f.x - sigma11) / sigma11, worst_u, r.frames.size());
  EXPECT_NEAR(f.x, sigma11, 1e-6 * sigma11);
  EXPECT_NEAR(f.y, 0.0, 1e-6 * sigma11);
  EXPECT_NEAR(f.z, 0.0, 1e-6 * sigma11);
  EXPECT_LE(worst_u, 1e-9);
}

// sigma22 of the uniaxial state F = diag(lambda, s, s): (mu / 3) J^(-5/3) (s^2 - lambda^2) + K (J - 1), J = lambda s^2.
double lateral_stress(double s, double l) {
  const double J = l * s * s;
  return kMu / 3.0 * std::pow(J, -5.0 / 3.0) * (s * s - l * l) + kBulk * (J - 1.0);
}

TEST(CalculixRun, FreeUniaxialStretchContractsAsTheNeoHookeanLaw) {
  if (!have_ccx()) GTEST_SKIP() << "ccx (CalculiX, Debian package calculix-ccx) is not on PATH";
  const double width = 1.0, length = 2.0;
  FemModel m = testing::tet_box({length, width, width}, {2, 1, 1}, kMaterial);
  const glm::ivec3 cells(2, 1, 1);
  const NodeSet xmin = testing::nodes_where(m, "XMIN", 0, 0.0), xmax = testing::nodes_where(m, "XMAX", 0, length);
  // The origin pinned and the node (0, w, 0) held in z remove the rigid motions the faces held in x leave.
  const NodeSet pin{"PIN", {testing::box_node(cells, 0, 0, 0)}}, roll{"ROLL", {testing::box_node(cells, 0, 1, 0)}};
  m.node_sets = {xmin, xmax, pin, roll};
  m.steps = {{"stretch",
              {{"XMIN", std::vector<glm::dvec3>(xmin.nodes.size(), glm::dvec3(0.0))},
               {"XMAX", std::vector<glm::dvec3>(xmax.nodes.size(), glm::dvec3((kStretch - 1.0) * length, 0, 0))},
               {"PIN", {glm::dvec3(0.0)}},
               {"ROLL", {glm::dvec3(0.0)}}}}};
  CalculixOptions o;
  m.prescribed_components["XMIN"] = {true, false, false};
  m.prescribed_components["XMAX"] = {true, false, false};
  m.prescribed_components["ROLL"] = {false, false, true};

  CalculixResults r;
  try {
    r = solve(calculix_deck(m, o));
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  // Bisection on [0.5, 1]: sigma22 < 0 at s = 0.5 (compressed volume), > 0 at s = 1 (J = 1.5).
  double lo = 0.5, hi = 1.0;
  ASSERT_LT(lateral_stress(lo, kStretch), 0.0);
  ASSERT_GT(lateral_stress(hi, kStretch), 0.0);
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i)
    (lateral_stress(0.5 * (lo + hi), kStretch) < 0.0 ? lo : hi) = 0.5 * (lo + hi);
  const double s = 0.5 * (lo + hi);
  const CalculixFrame& end = r.end_of_step(1);
  const glm::dvec3 corner = end.displacement_mm[static_cast<std::size_t>(testing::box_node(cells, 2, 1, 1))];
  const double expected = (s - 1.0) * width;
  const double J = kStretch * s * s;
  const double sigma11 = 2.0 * kMu / 3.0 * std::pow(J, -5.0 / 3.0) * (kStretch * kStretch - s * s) + kBulk * (J - 1.0);
  const double force = force_on(end, xmax).x, expected_force = sigma11 * s * s * width * width;
  std::printf(
      "uniaxial: s = %.9f, J = %.6f; ccx free corner u = (%.7g, %.7g, %.7g) mm, expected lateral %.7g mm, "
      "relative errors %.2e, %.2e; end force %.7g N vs sigma11 * s^2 w^2 = %.7g N (%.2e)\n",
      s, J, corner.x, corner.y, corner.z, expected, std::abs(corner.y - expected) / std::abs(expected),
      std::abs(corner.z - expected) / std::abs(expected), force, expected_force,
      std::abs(force - expected_force) / expected_force);
  EXPECT_NEAR(corner.x, (kStretch - 1.0) * length, 1e-9);
  EXPECT_NEAR(corner.y, expected, 1e-3 * std::abs(expected));
  EXPECT_NEAR(corner.z, expected, 1e-3 * std::abs(expected));
  EXPECT_NEAR(force, expected_force, 1e-5 * expected_force);
}

}  // namespace
}  // namespace ivorybill::fem

namespace ivorybill::fem {
namespace {

// The same non-homogeneous model solved by ccx and by the built-in solver: a two-material bar (TetGen's
// irregular mesh would do as well; the Kuhn mesh keeps node sets exact), one end held, the other pulled,
// lifted and turned 30 degrees in two steps, the sides free. Both minimise the same energy on the same
// C3D4 elements, so they agree to their convergence tolerances and ccx's 7 printed digits.
TEST(CalculixRun, BuiltInSolverMatchesCalculixOnANonHomogeneousModel) {
  if (!have_ccx()) GTEST_SKIP() << "ccx (CalculiX, Debian package calculix-ccx) is not on PATH";
  const glm::ivec3 cells(8, 3, 2);
  FemModel m = testing::tet_box({4.0, 1.5, 1.0}, cells, kMaterial);
  // The far half is a stiffer material: the field is not homogeneous even without the turn.
  m.materials.push_back({"STIFF", 5.0 * kMaterial.c10_mpa, kMaterial.d1_per_mpa / 5.0, "[E] test material"});
  ElementSet stiff{"STIFFHALF", {}, "STIFF"}, soft{"SOFTHALF", {}, kMaterial.name};
  for (std::int32_t e : m.element_sets[0].elements) {
    glm::dvec3 c(0.0);
    for (std::int32_t n : m.tets[static_cast<std::size_t>(e)]) c += 0.25 * m.nodes[static_cast<std::size_t>(n)];
    (c.x > 2.0 ? stiff : soft).elements.push_back(e);
  }
  m.element_sets = {soft, stiff};
  const NodeSet held = testing::nodes_where(m, "HELD", 0, 0.0), moved = testing::nodes_where(m, "MOVED", 0, 4.0);
  m.node_sets = {held, moved};
  const glm::dvec3 centre(4.0, 0.75, 0.5);
  for (int k = 1; k <= 2; ++k) {
    const double angle = k * 15.0 * M_PI / 180.0, c = std::cos(angle), s = std::sin(angle);
    std::vector<glm::dvec3> u;
    for (std::int32_t n : moved.nodes) {
      const glm::dvec3 r = m.nodes[static_cast<std::size_t>(n)] - centre;  // turned about the bar's axis
      const glm::dvec3 turned(r.x, c * r.y - s * r.z, s * r.y + c * r.z);
      u.push_back(turned - r + static_cast<double>(k) * glm::dvec3(0.4, 0.0, 0.3));
    }
    m.steps.push_back({"turn" + std::to_string(k),
                       {{"HELD", std::vector<glm::dvec3>(held.nodes.size(), glm::dvec3(0.0))}, {"MOVED", u}}});
  }
  CalculixResults ccx;
  try {
    ccx = solve(calculix_deck(m));
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  StaticSolverOptions tight;
  tight.residual_tolerance = tight.correction_tolerance = 1e-10;
  const StaticSolution ours = solve_static(m, tight);
  for (int step = 1; step <= 2; ++step) {
    const CalculixFrame& theirs = ccx.end_of_step(step);
    const StaticStepResult& mine = ours.steps[static_cast<std::size_t>(step - 1)];
    const double relative_l2 = testing::relative_l2_difference(mine.displacement_mm, theirs.displacement_mm);
    std::printf("[ vs ccx ] step %d: relative L2 displacement difference %.2e;", step, relative_l2);
    EXPECT_LT(relative_l2, 1e-5);
    for (const NodeSet& set : m.node_sets) {
      glm::dvec3 f_mine(0.0), f_theirs = force_on(theirs, set);
      for (std::int32_t n : set.nodes) f_mine += mine.reaction_force_n[static_cast<std::size_t>(n)];
      const double relative = glm::length(f_mine - f_theirs) / glm::length(f_theirs);
      std::printf(" %s force (%.5g, %.5g, %.5g) N, relative difference %.2e;", set.name.c_str(), f_theirs.x, f_theirs.y,
                  f_theirs.z, relative);
      EXPECT_LT(relative, 1e-4) << set.name;
    }
    std::printf("\n");
  }
}

}  // namespace
}  // namespace ivorybill::fem
