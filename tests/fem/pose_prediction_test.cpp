// The prediction measures: nearest distances equal a brute-force search (flat and solid point sets, queries far
// outside them), the summary's statistics, and the rigid carry recovering a known rigid motion.
#include "fem/pose_prediction.h"

#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"

namespace ivorybill::fem {
namespace {

using ::testing::HasSubstr;

double brute_force(const glm::dvec3& p, const std::vector<glm::dvec3>& to) {
  double best = 1e300;
  for (const glm::dvec3& q : to) best = std::min(best, glm::length(p - q));
  return best;
}

TEST(NearestDistances, EqualABruteForceSearchOnSolidAndFlatSets) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (const double flatness : {1.0, 0.0}) {  // a cube of points, then a plane of them (a membrane's fold)
    std::vector<glm::dvec3> to, from;
    for (int i = 0; i < 3000; ++i) to.emplace_back(u(rng), u(rng), flatness * u(rng));
    for (int i = 0; i < 500; ++i) from.emplace_back(3.0 * u(rng), 3.0 * u(rng), 3.0 * u(rng));  // many outside
    const std::vector<double> d = nearest_distances(from, to);
    for (std::size_t i = 0; i < from.size(); ++i) ASSERT_NEAR(d[i], brute_force(from[i], to), 1e-12) << i;
  }
  // One target point: every distance is to it.
  EXPECT_NEAR(nearest_distances({{3, 4, 0}}, {{0, 0, 0}})[0], 5.0, 1e-12);
}

TEST(NearestDistances, BadInputIsNamed) {
  EXPECT_THROW(nearest_distances({{0, 0, 0}}, {}), InvalidInputError);
  try {
    nearest_distances({{0, 0, 0}, {NAN, 0, 0}}, {{1, 1, 1}});
    FAIL() << "a NaN point was measured";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("point 1 is not finite"));
  }
}

TEST(SummariseDistances, MeanMedianP95AndMax) {
  std::vector<double> d;
  for (int i = 100; i >= 0; --i) d.push_back(i);  // 0..100, unsorted
  const DistanceSummary s = summarise_distances(d);
  EXPECT_EQ(s.points, 101u);
  EXPECT_DOUBLE_EQ(s.mean_mm, 50.0);
  EXPECT_DOUBLE_EQ(s.median_mm, 50.0);
  EXPECT_DOUBLE_EQ(s.p95_mm, 95.0);
  EXPECT_DOUBLE_EQ(s.max_mm, 100.0);
}

FemModel four_nodes() {
  FemModel m;
  m.nodes = {{0, 0, 0}, {10, 0, 0}, {0, 5, 0}, {0, 0, 3}, {4, 4, 4}};
  m.node_sets = {{"A", {0, 1}}, {"B", {2, 3}}};
  return m;
}

TEST(RigidlyCarriedNodes, RecoverAKnownRigidMotion) {
  const FemModel m = four_nodes();
  const glm::dmat4 t = glm::rotate(glm::translate(glm::dmat4(1.0), glm::dvec3(1, -2, 3)), 0.7, glm::dvec3(1, 2, 2));
  const auto move = [&](const glm::dvec3& x) { return glm::dvec3(t * glm::dvec4(x, 1.0)); };
  LoadStep step{"pose_1", {}};
  for (const NodeSet& s : m.node_sets)
    for (std::int32_t n : s.nodes)
      step.displacement_mm[s.name].push_back(move(m.nodes[static_cast<std::size_t>(n)]) -
                                             m.nodes[static_cast<std::size_t>(n)]);
  const std::vector<glm::dvec3> carried = rigidly_carried_nodes(m, step);
  ASSERT_EQ(carried.size(), m.nodes.size());
  for (std::size_t n = 0; n < m.nodes.size(); ++n)  // the free node 4 too
    EXPECT_NEAR(glm::length(carried[n] - move(m.nodes[n])), 0.0, 1e-10) << n;
}

TEST(RigidlyCarriedNodes, TooFewOrCollinearNodesAreRefused) {
  FemModel m = four_nodes();
  LoadStep two{"pose_1", {{"A", {{0, 0, 1}, {0, 0, 1}}}}};
  try {
    rigidly_carried_nodes(m, two);
    FAIL() << "two nodes determined a rigid motion";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("prescribes 2 nodes"));
  }
  m.nodes[2] = {5, 0, 0}, m.nodes[3] = {7, 0, 0};  // all four prescribed nodes on the x axis
  LoadStep line{"pose_1", {{"A", {{0, 0, 1}, {0, 0, 1}}}, {"B", {{0, 0, 1}, {0, 0, 1}}}}};
  EXPECT_THROW(rigidly_carried_nodes(m, line), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::fem
