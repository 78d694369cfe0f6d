// The built-in solver's convergence under refinement: a smooth deformation prescribed on the whole boundary of
// the unit cube, solved on three nested Kuhn meshes (4, 8, 16 cells a side; the coarse mesh's nodes are nodes of
// both finer ones). The field is the gradient of the harmonic e^x cos y: an exact solution of linear
// elasticity, so at small amplitude the error is measured against it; at large amplitude (strains of 30 %) the
// observed order comes from the differences of successive solutions. Linear tetrahedra converge with order 2 in
// displacement for smooth solutions once the mesh resolves the field.
#include <cmath>

#include <gtest/gtest.h>

#include "fem/static_solver.h"
#include "fem/tet_boundary.h"
#include "tet_box.h"

namespace ivorybill::fem {
namespace {

// Poisson's ratio 0.3 at small strain (K = 2 mu (1 + nu) / (3 (1 - 2 nu))): linear tetrahedra lock when nearly
// incompressible, which hides their order behind the locking until very fine meshes.
const NeoHookean kFoam{"FOAM", 0.5, 2.0 / (2.0 * 1.3 / 1.2), "[E] test material"};

glm::dvec3 harmonic_field(const glm::dvec3& x, double amplitude) {
  return amplitude * glm::dvec3(std::exp(x.x) * std::cos(x.y), -std::exp(x.x) * std::sin(x.y), 0.0);
}

std::vector<glm::dvec3> solve_refined(int n, double amplitude) {
  FemModel m = testing::tet_box({1, 1, 1}, {n, n, n}, kFoam);
  m.node_sets = {{"BOUNDARY", boundary_nodes(m)}};
  std::vector<glm::dvec3> u;
  for (std::int32_t b : m.node_sets[0].nodes)
    u.push_back(harmonic_field(m.nodes[static_cast<std::size_t>(b)], amplitude));
  m.steps = {{"bend", {{"BOUNDARY", u}}}};
  StaticSolverOptions o;
  o.residual_tolerance = o.correction_tolerance = 1e-10;
  return solve_static(m, o).steps[0].displacement_mm;
}

struct Orders {
  double from_differences = 0.0;  // log2 |u_h - u_h/2| / |u_h/2 - u_h/4|
  double against_exact = 0.0;     // log2 |u_h/2 - exact| / |u_h/4 - exact|, meaningful at small amplitude
};

Orders observed_orders(double amplitude) {
  const int n = 4;
  const std::vector<glm::dvec3> u1 = solve_refined(n, amplitude), u2 = solve_refined(2 * n, amplitude),
                                u4 = solve_refined(4 * n, amplitude);
  double d12 = 0.0, d24 = 0.0, e2 = 0.0, e4 = 0.0;
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const glm::dvec3 a = u1[static_cast<std::size_t>(testing::box_node(glm::ivec3(n), i, j, k))];
        const glm::dvec3 b = u2[static_cast<std::size_t>(testing::box_node(glm::ivec3(2 * n), 2 * i, 2 * j, 2 * k))];
        const glm::dvec3 c = u4[static_cast<std::size_t>(testing::box_node(glm::ivec3(4 * n), 4 * i, 4 * j, 4 * k))];
        const glm::dvec3 exact = harmonic_field(glm::dvec3(i, j, k) / double(n), amplitude);
        d12 += glm::dot(a - b, a - b);
        d24 += glm::dot(b - c, b - c);
        e2 += glm::dot(b - exact, b - exact);
        e4 += glm::dot(c - exact, c - exact);
      }
  std::printf(
      "[ refinement ] amplitude %g: |u_h - u_h/2| %.3e, |u_h/2 - u_h/4| %.3e, |u_h/2 - exact| %.3e, "
      "|u_h/4 - exact| %.3e mm (RMS over the coarse nodes)\n",
      amplitude, std::sqrt(d12), std::sqrt(d24), std::sqrt(e2), std::sqrt(e4));
  return {0.5 * std::log2(d12 / d24), 0.5 * std::log2(e2 / e4)};
}

TEST(StaticSolverRefinement, SmallStrainConvergesWithOrderTwoAgainstTheExactField) {
  const Orders o = observed_orders(1e-6);
  std::printf("[ refinement ] small strain: order %.3f from differences, %.3f against the exact field\n",
              o.from_differences, o.against_exact);
  EXPECT_NEAR(o.against_exact, 2.0, 0.15);
  EXPECT_NEAR(o.from_differences, 2.0, 0.3);
}

TEST(StaticSolverRefinement, LargeStrainConvergesWithOrderNearTwo) {
  const Orders o = observed_orders(0.1);  // displacements to 0.27 mm on the unit cube: strains to 30 %
  std::printf("[ refinement ] large strain: order %.3f from differences\n", o.from_differences);
  EXPECT_NEAR(o.from_differences, 2.0, 0.45);
}

}  // namespace
}  // namespace ivorybill::fem
