// The skin measures on shapes with known answers: a box's volume, a cylinder's cross-section, a triangle
// turned inside out, points inside and outside a closed box.
#include "motion/skin_measures.h"

#include <cmath>

#include <gtest/gtest.h>

#include "motion/motion_cycle.h"

namespace ivorybill::motion {
namespace {

// A closed cylinder along X (radius r, length len), outward oriented, n around, m along.
TriMesh cylinder(double r, double len, int n, int m) {
  TriMesh t;
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * M_PI * i / n;
      t.vertices.push_back({len * j / m, r * std::cos(a), r * std::sin(a)});
    }
  auto at = [&](int i, int j) { return static_cast<std::int32_t>(j * n + (i % n)); };
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      t.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      t.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  const auto c0 = static_cast<std::int32_t>(t.vertices.size());
  t.vertices.push_back({0, 0, 0});
  t.vertices.push_back({len, 0, 0});
  for (int i = 0; i < n; ++i) {
    t.triangles.push_back({c0, at(i + 1, 0), at(i, 0)});
    t.triangles.push_back({c0 + 1, at(i, m), at(i + 1, m)});
  }
  return t;
}

TEST(SkinMeasures, VolumeAndSectionOfACylinder) {
  const int n = 64;
  const TriMesh c = cylinder(5.0, 100.0, n, 20);
  const double polygon = 0.5 * n * 25.0 * std::sin(2.0 * M_PI / n);  // the inscribed polygon's area
  EXPECT_NEAR(enclosed_volume_mm3(c.vertices, c), polygon * 100.0, 1e-6);
  EXPECT_NEAR(cross_section_area_mm2(c.vertices, c, {52.5, 0, 0}, {1, 0, 0}, 20.0), polygon, 1e-6);
  // Only the edges within the radius count: none within 1 mm of a point 10 mm off the axis.
  EXPECT_NEAR(cross_section_area_mm2(c.vertices, c, {52.5, 12, 0}, {1, 0, 0}, 1.0), 0.0, 1e-12);
}

TEST(SkinMeasures, InsideOutsideAndInversion) {
  const TriMesh c = cylinder(5.0, 100.0, 32, 10);
  const std::vector<glm::dvec3> points = {{50, 0, 0}, {50, 4, 0}, {50, 6, 0}, {-1, 0, 0}};
  EXPECT_NEAR(fraction_outside(points, c.vertices, c), 0.5, 1e-12);
  std::vector<glm::dvec3> moved = c.vertices;
  const std::vector<glm::dmat3> still(c.vertices.size(), glm::dmat3(1.0));
  EXPECT_EQ(inverted_triangles(c, moved, still), 0u);
  std::swap(moved[c.triangles[0][1]], moved[c.triangles[0][2]]);  // two vertices exchanged: that triangle flips
  EXPECT_GE(inverted_triangles(c, moved, still), 1u);
}

// A straight arm along x (root and shoulder at 0, elbow at 50, wrist at 100 mm), at rest in all its frames.
MotionCycle straight_arm(std::size_t frames) {
  MotionCycle cycle;
  cycle.period_s = 0.1;
  const char* names[] = {"root", "l_shoulder", "l_elbow", "l_wrist"};
  const double x[] = {0.0, 0.0, 50.0, 100.0};
  for (int j = 0; j < 4; ++j) {
    glm::dmat4 w(1.0);
    w[3] = glm::dvec4(x[j], 0.0, 0.0, 1.0);
    cycle.joints.push_back({names[j], j == 0 ? "" : names[j - 1], w});
  }
  std::vector<glm::dmat4> rest;
  for (const auto& j : cycle.joints) rest.push_back(j.rest_world);
  cycle.world.assign(frames, rest);
  return cycle;
}

// A straight arm along the cylinder's axis, at rest in every frame: the volume and sections stay at 100 %, no
// triangle inverts, and a bone inside stays inside.
TEST(SkinMeasures, ARestingCycleMeasuresItsRest) {
  const TriMesh c = cylinder(5.0, 100.0, 48, 20);
  MotionCycle cycle = straight_arm(4);
  SkinBinding b;
  b.joints = {"l_elbow"};
  b.joint_index.assign(c.vertices.size(), {0, 0, 0, 0});
  b.weight.assign(c.vertices.size(), {1.0f, 0.0f, 0.0f, 0.0f});
  const std::vector<std::vector<glm::dvec3>> frames(4, c.vertices);
  TriMesh bone = cylinder(1.0, 40.0, 8, 2);
  for (auto& v : bone.vertices) v.x += 30.0;
  const SkinCycleMeasures m = measure_skin_cycle(c, b, cycle, frames, {{2, &bone}}, 4, 50);
  ASSERT_EQ(m.volume_mm3.size(), 4u);
  EXPECT_NEAR(m.volume_mm3[2] / m.rest_volume_mm3, 1.0, 1e-12);
  const double polygon = 0.5 * 48 * 25.0 * std::sin(2.0 * M_PI / 48);
  EXPECT_NEAR(m.rest_section_mm2.at("l_mid_forearm"), polygon, 1e-6);
  EXPECT_NEAR(m.section_mm2.at("l_elbow")[1], m.rest_section_mm2.at("l_elbow"), 1e-9);
  EXPECT_EQ(m.inverted[3], 0u);
  EXPECT_GT(m.bone_points, 0u);
  EXPECT_EQ(m.bone_outside_rest, 0.0);
  const nlohmann::json j = m.to_json();
  EXPECT_NEAR(j["volume"]["max_percent_of_rest"].get<double>(), 100.0, 1e-9);
}

// A triangle turned by what its weights blend is not turned over, though its dominant joint turned much farther:
// weights 0.4 to an elbow turned 180 deg and 0.6 to joints at rest blend into a turn of 2 atan(0.4 / 0.6) = 67 deg,
// 113 deg short of the elbow's.
TEST(SkinMeasures, ATriangleFollowingItsBlendedTurnIsNotInverted) {
  const TriMesh c = cylinder(5.0, 100.0, 24, 10);
  MotionCycle cycle = straight_arm(2);
  const glm::dmat3 half_turn(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);  // 180 deg about the tube's axis
  cycle.world[1][2] = cycle.joints[2].rest_world * glm::dmat4(half_turn);
  cycle.world[1][3] = cycle.world[1][2] * glm::inverse(cycle.joints[2].rest_world) * cycle.joints[3].rest_world;
  SkinBinding b;
  b.joints = {"l_elbow", "l_shoulder", "root"};
  b.joint_index.assign(c.vertices.size(), {0, 1, 2, 0});
  b.weight.assign(c.vertices.size(), {0.4f, 0.3f, 0.3f, 0.0f});
  const double angle = 2.0 * std::atan(0.4 / 0.6), co = std::cos(angle), si = std::sin(angle);
  std::vector<glm::dvec3> turned;
  for (const glm::dvec3& p : c.vertices) turned.push_back({p.x, co * p.y - si * p.z, si * p.y + co * p.z});
  const SkinCycleMeasures m = measure_skin_cycle(c, b, cycle, {c.vertices, turned}, {}, 2, 0);
  const std::size_t side = 2 * 24 * 10;  // the tube's side; its end caps face along the axis and never turn over
  EXPECT_EQ(m.inverted[0], 0u);
  EXPECT_EQ(m.inverted_blended[0], 0u);
  EXPECT_EQ(m.inverted[1], side);  // every side triangle is 113 deg off the elbow's turn
  EXPECT_EQ(m.inverted_blended[1], 0u);
  // The same skin turned a half turn beyond its blend (247 deg, 67 deg past the elbow's) is turned over against
  // the blend, not against the elbow.
  std::vector<glm::dvec3> back;
  for (const glm::dvec3& p : c.vertices) back.push_back({p.x, -co * p.y + si * p.z, -si * p.y - co * p.z});
  const SkinCycleMeasures w = measure_skin_cycle(c, b, cycle, {c.vertices, back}, {}, 2, 0);
  EXPECT_EQ(w.inverted[1], 0u);
  EXPECT_EQ(w.inverted_blended[1], side);
  EXPECT_EQ(w.to_json()["inverted_triangles_blended_max"].get<std::size_t>(), side);
}

}  // namespace
}  // namespace ivorybill::motion
