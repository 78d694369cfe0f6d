// The built-in neo-Hookean solver's verification ladder: a large-strain affine patch test on an irregular
// TetGen mesh (interior nodes free) reproduces the homogeneous field and CalculiX's closed-form stress; a rigid
// rotation of the boundary gives no stress; a free uniaxial stretch contracts as the law says; and the refusals
// (conflicting prescriptions, a free piece, a step that cannot converge, bad options). The convergence order
// under refinement is in static_solver_slow_test.cpp.
#include "fem/static_solver.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "core/error.h"
#include "fem/element_fields.h"
#include "fem/neo_hookean_law.h"
#include "fem/tet_boundary.h"
#include "fem/tet_meshing.h"
#include "surface_fixtures.h"
#include "tet_box.h"

namespace ivorybill::fem {
namespace {

// The verification asks more than the defaults (the CalculiX export's 1e-6): the closed forms hold to rounding.
StaticSolverOptions tight() {
  StaticSolverOptions o;
  o.residual_tolerance = o.correction_tolerance = 1e-10;
  return o;
}

using ::testing::HasSubstr;

const NeoHookean kRubber{"RUBBER", 0.5, 0.02, "[E] test material"};  // mu 1 MPa, K 100 MPa

// An irregular mesh: TetGen's quality mesh of a sphere of radius 2 mm with interior nodes.
FemModel sphere_model() {
  TetMeshOptions o;
  o.max_volume_mm3 = 0.05;
  TetMeshResult r = tetrahedralize_surface(surface::testing::icosphere({{0.3, -0.2, 0.1}, 2.0}, 2), {}, o);
  FemModel m = std::move(r.model);
  m.materials = {kRubber};
  m.element_sets[0].material = kRubber.name;
  return m;
}

glm::dvec3 apply(const Eigen::Matrix3d& A, const glm::dvec3& x) {
  const Eigen::Vector3d y = A * Eigen::Vector3d(x.x, x.y, x.z);
  return {y.x(), y.y(), y.z()};
}

// Each boundary node moved by (A - I) X, in the given number of steps (a path of equal parts of A's motion
// when A is a rotation is not needed: the patch test's F is reached along the chord).
void prescribe_affine(FemModel& m, const NodeSet& boundary, const Eigen::Matrix3d& A, int steps) {
  m.node_sets = {boundary};
  m.steps.clear();
  for (int s = 1; s <= steps; ++s) {
    std::vector<glm::dvec3> u;
    for (std::int32_t n : boundary.nodes) {
      const glm::dvec3& x = m.nodes[static_cast<std::size_t>(n)];
      u.push_back(static_cast<double>(s) / steps * (apply(A, x) - x));
    }
    m.steps.push_back({"step" + std::to_string(s), {{boundary.name, u}}});
  }
}

TEST(StaticSolver, AffinePatchTestOnAnIrregularMeshIsExact) {
  FemModel m = sphere_model();
  const NodeSet boundary{"BOUNDARY", boundary_nodes(m)};
  ASSERT_GT(m.nodes.size() - boundary.nodes.size(), 100u) << "the mesh needs interior nodes";
  Eigen::Matrix3d F;
  F << 1.4, 0.25, -0.1, 0.05, 0.85, 0.2, -0.15, 0.1, 1.2;  // det 1.47: stretch, shear and volume change
  prescribe_affine(m, boundary, F, 1);
  const StaticSolution s = solve_static(m, tight());
  ASSERT_EQ(s.steps.size(), 1u);
  const std::vector<glm::dvec3>& u = s.steps[0].displacement_mm;
  double worst_u = 0.0, scale = 0.0;
  for (std::size_t n = 0; n < m.nodes.size(); ++n) {
    const glm::dvec3 exact = apply(F, m.nodes[n]) - m.nodes[n];
    worst_u = std::max(worst_u, glm::length(u[n] - exact));
    scale = std::max(scale, glm::length(exact));
  }
  const Eigen::Matrix3d sigma = neo_hookean_cauchy(kRubber, F);
  double worst_s = 0.0;
  for (const ElementField& f : element_fields(m, u))
    worst_s = std::max(worst_s, (f.cauchy_stress_mpa - sigma).cwiseAbs().maxCoeff());
  std::printf(
      "[ patch ] %zu nodes (%zu free), %zu tets: largest displacement error %.2e of %.3f mm, stress error %.2e "
      "of %.3f MPa; %d increments, %d iterations, %.3f s\n",
      m.nodes.size(), m.nodes.size() - boundary.nodes.size(), m.tets.size(), worst_u, scale, worst_s,
      sigma.cwiseAbs().maxCoeff(), s.steps[0].increments, s.steps[0].iterations, s.seconds);
  EXPECT_LT(worst_u / scale, 1e-10);
  EXPECT_LT(worst_s / sigma.cwiseAbs().maxCoeff(), 1e-8);
}

TEST(StaticSolver, RigidRotationGivesNoStress) {
  FemModel m = sphere_model();
  const NodeSet boundary{"BOUNDARY", boundary_nodes(m)};
  // 120 degrees about a skew axis, in four steps: the chord of one step stays far from crushing elements.
  m.node_sets = {boundary};
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -1).normalized();
  for (int k = 1; k <= 4; ++k) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(k * M_PI / 6.0, axis).toRotationMatrix();
    std::vector<glm::dvec3> u;
    for (std::int32_t n : boundary.nodes)
      u.push_back(apply(R, m.nodes[static_cast<std::size_t>(n)]) - m.nodes[static_cast<std::size_t>(n)]);
    m.steps.push_back({"turn" + std::to_string(k), {{boundary.name, u}}});
  }
  const StaticSolution s = solve_static(m, tight());
  double worst = 0.0, worst_j = 0.0;
  for (const ElementField& f : element_fields(m, s.steps.back().displacement_mm)) {
    worst = std::max(worst, f.cauchy_stress_mpa.cwiseAbs().maxCoeff());
    worst_j = std::max(worst_j, std::abs(f.volume_ratio - 1.0));
  }
  std::printf("[ rotation ] largest stress %.2e MPa (mu = 1 MPa), largest |J - 1| %.2e\n", worst, worst_j);
  EXPECT_LT(worst, 1e-8 * kRubber.shear_modulus_mpa());
  EXPECT_LT(worst_j, 1e-10);
}

// sigma22 of the uniaxial state F = diag(l, s, s) in the law: (mu / 3) J^(-5/3) (s^2 - l^2) + K (J - 1).
double lateral_stress(double s, double l) {
  const double J = l * s * s, mu = kRubber.shear_modulus_mpa(), K = kRubber.bulk_modulus_mpa();
  return mu / 3.0 * std::pow(J, -5.0 / 3.0) * (s * s - l * l) + K * (J - 1.0);
}

TEST(StaticSolver, FreeUniaxialStretchContractsAsTheLaw) {
  const glm::ivec3 cells(4, 2, 2);
  FemModel m = testing::tet_box({2, 1, 1}, cells, kRubber);
  const NodeSet xmin = testing::nodes_where(m, "XMIN", 0, 0.0), xmax = testing::nodes_where(m, "XMAX", 0, 2.0);
  const NodeSet pin{"PIN", {testing::box_node(cells, 0, 0, 0)}}, roll{"ROLL", {testing::box_node(cells, 0, 2, 0)}};
  m.node_sets = {xmin, xmax, pin, roll};
  m.prescribed_components = {
      {"XMIN", {true, false, false}}, {"XMAX", {true, false, false}}, {"ROLL", {false, false, true}}};
  const double l = 1.5;
  m.steps = {{"stretch",
              {{"XMIN", std::vector<glm::dvec3>(xmin.nodes.size(), glm::dvec3(0.0))},
               {"XMAX", std::vector<glm::dvec3>(xmax.nodes.size(), glm::dvec3((l - 1.0) * 2.0, 0, 0))},
               {"PIN", {glm::dvec3(0.0)}},
               {"ROLL", {glm::dvec3(0.0)}}}}};
  const StaticSolution sol = solve_static(m, tight());
  double lo = 0.5, hi = 1.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i)
    (lateral_stress(0.5 * (lo + hi), l) < 0.0 ? lo : hi) = 0.5 * (lo + hi);
  const double s = 0.5 * (lo + hi);
  const glm::dvec3 corner = sol.steps[0].displacement_mm[static_cast<std::size_t>(testing::box_node(cells, 4, 2, 2))];
  glm::dvec3 force(0.0);
  for (std::int32_t n : xmax.nodes) force += sol.steps[0].reaction_force_n[static_cast<std::size_t>(n)];
  const double J = l * s * s, mu = kRubber.shear_modulus_mpa(), K = kRubber.bulk_modulus_mpa();
  const double sigma11 = 2.0 * mu / 3.0 * std::pow(J, -5.0 / 3.0) * (l * l - s * s) + K * (J - 1.0);
  std::printf("[ uniaxial ] s = %.9f; corner lateral u (%.10f, %.10f) mm, expected %.10f; force %.9f N vs %.9f N\n", s,
              corner.y, corner.z, s - 1.0, force.x, sigma11 * s * s);
  EXPECT_NEAR(corner.y, s - 1.0, 1e-9);
  EXPECT_NEAR(corner.z, s - 1.0, 1e-9);
  EXPECT_NEAR(force.x, sigma11 * s * s, 1e-8 * sigma11);
}

FemModel two_cube_model() {
  FemModel m = testing::tet_box({2, 1, 1}, {2, 1, 1}, kRubber);
  m.node_sets = {testing::nodes_where(m, "XMIN", 0, 0.0), testing::nodes_where(m, "XMAX", 0, 2.0)};
  m.steps = {{"pull",
              {{"XMIN", std::vector<glm::dvec3>(4, glm::dvec3(0.0))},
               {"XMAX", std::vector<glm::dvec3>(4, glm::dvec3(0.5, 0, 0))}}}};
  return m;
}

std::string error_of(const FemModel& m, const StaticSolverOptions& o = {}) {
  try {
    solve_static(m, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "none";
}

TEST(StaticSolver, RefusesConflictsFreePiecesNonConvergenceAndBadOptions) {
  FemModel m = two_cube_model();
  EXPECT_EQ(error_of(m), "none");

  FemModel conflict = m;
  conflict.node_sets.push_back({"CORNER", {conflict.node_sets[1].nodes[0]}});
  conflict.steps[0].displacement_mm["CORNER"] = {glm::dvec3(0.4, 0, 0)};
  EXPECT_THAT(error_of(conflict), HasSubstr("prescribes node"));
  EXPECT_THAT(error_of(conflict), HasSubstr("component x"));

  FemModel loose = m;  // only one face held in x: the body can slide and turn
  loose.prescribed_components["XMIN"] = {true, false, false};
  loose.prescribed_components["XMAX"] = {true, false, false};
  EXPECT_THAT(error_of(loose), HasSubstr("singular"));

  FemModel crushed = m;  // the far face pushed through the near one
  crushed.steps[0].displacement_mm["XMAX"] = std::vector<glm::dvec3>(4, glm::dvec3(-2.5, 0, 0));
  StaticSolverOptions few;
  few.min_increment = 0.05;
  EXPECT_THAT(error_of(crushed, few), HasSubstr("does not converge"));
  EXPECT_THAT(error_of(crushed, few), HasSubstr("Try splitting the step"));

  StaticSolverOptions bad;
  bad.min_increment = 0.5;
  EXPECT_THAT(error_of(m, bad), HasSubstr("increments min 0.5 <= initial 0.1"));
  bad = {};
  bad.max_iterations = 0;
  EXPECT_THAT(error_of(m, bad), HasSubstr("max_iterations is 0"));
  FemModel soft = m;
  soft.materials[0].c10_mpa = -1.0;
  EXPECT_THAT(error_of(soft), HasSubstr("both must be > 0"));
}

}  // namespace
}  // namespace ivorybill::fem
