// Joints placed by rules on bones built in code and named by landmarks: where bones meet, across a gap, a
// meeting at a bone's middle, a fragment of a leg, end sites, and the neck's centreline.
#include "rig/rule_joints.h"

#include <cmath>
#include <functional>
#include <map>

#include <gtest/gtest.h>

namespace ivorybill::rig {
namespace {

using glm::dvec3;

// A flat-ended cylinder from a to b.
struct Rod {
  std::string name;
  dvec3 a, b;
  double radius;
  bool contains(const dvec3& p) const {
    const dvec3 ab = b - a;
    const double t = glm::dot(p - a, ab) / glm::dot(ab, ab);
    return t >= -1e-9 && t <= 1.0 + 1e-9 && glm::length(p - (a + t * ab)) <= radius;
  }
};

// The rods as one mask on 1 mm voxels covering [-60, 60]^2 x [-30, 30] mm, separated with a landmark at each
// rod's middle naming it, and the rule joints by name.
std::map<std::string, CentreEstimate> place(const std::vector<Rod>& rods) {
  LabelMap m;
  m.geometry.dims = {121, 121, 61};
  m.geometry.origin = dvec3(-60, -60, -30);
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < m.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < m.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < m.geometry.dims[0]; ++i) {
        const dvec3 p = m.geometry.index_to_physical(dvec3(i, j, k));
        for (const Rod& r : rods)
          if (r.contains(p)) m.at(i, j, k) = 1;
      }
  std::vector<BoneSeed> seeds;
  for (const Rod& r : rods) seeds.push_back({r.name, 0.5 * (r.a + r.b)});
  const BoneSeparationResult sep = separate_bones(m, Plane{dvec3(1, 0, 0), dvec3(0.0)}, seeds);
  std::map<std::string, CentreEstimate> out;
  for (CentreEstimate& e : rule_joint_centres(sep)) out[e.joint] = e;
  return out;
}

TEST(RuleJoints, SeparateVertebraeMeetWhereTheyTouchAndATailAcrossAGapAtItsEnd) {
  // Column along y (anterior +y): synsacrum, thoracic spine, five cervicals, skull; a pygostyle 6 mm behind.
  std::vector<Rod> rods = {{"synsacrum", {0, -40, 0}, {0, -20, 0}, 4.0},
                           {"thoracic_spine", {0, -19, 0}, {0, 0, 0}, 3.0}};
  for (int i = 1; i <= 5; ++i)
    rods.push_back({"cervical_" + std::to_string(i), {0, 1.0 + 8 * (i - 1), 0}, {0, 7.0 + 8 * (i - 1), 0}, 2.0});
  rods.push_back({"skull", {0, 41, 0}, {0, 55, 0}, 6.0});
  rods.push_back({"pygostyle", {0, -58, 0}, {0, -50, 0}, 2.0});
  const auto j = place(rods);
  // Each neck joint in the one-voxel joint space between its two vertebrae.
  for (int i = 2; i <= 5; ++i) {
    const CentreEstimate& e = j.at("neck_" + std::to_string(i));
    ASSERT_TRUE(e.identifiable) << e.reason;
    EXPECT_LT(glm::length(e.centre - dvec3(0, 8.0 * (i - 1), 0)), 0.75) << e.joint << " " << e.method;
    EXPECT_LT(e.sd_mm(), 3.0) << e.joint;  // the meeting disc's spread (radius 2 mm) and the quantisation
  }
  ASSERT_TRUE(j.at("head").identifiable) << j.at("head").reason;
  EXPECT_NEAR(j.at("head").centre.y, 40.0, 1.5);
  // The pygostyle hangs 10 mm behind the synsacrum: its end cap toward it (the voxels within its radius of its
  // end at y = -50), not the gap's middle.
  const CentreEstimate& tail = j.at("tail_base");
  ASSERT_TRUE(tail.identifiable) << tail.reason;
  EXPECT_NE(tail.method.find("end cap of pygostyle"), std::string::npos) << tail.method;
  EXPECT_NEAR(tail.centre.y, -51.0, 1.5);
  // End sites: the skull's most anterior voxel, sd two voxels along the axis.
  ASSERT_TRUE(j.at("bill_tip").identifiable);
  EXPECT_NEAR(j.at("bill_tip").centre.y, 55.0, 1e-9);
  EXPECT_NEAR(j.at("bill_tip").sd_mm(), std::sqrt(4.0 + 1.0 / 12.0), 1e-9);
}

TEST(RuleJoints, AFemurFragmentAndAMidShaftMeetingAreReportedNotPlaced) {
  std::vector<Rod> rods = {{"synsacrum", {0, -40, 0}, {0, -10, 0}, 4.0},
                           {"thoracic_spine", {0, -9, 0}, {0, 55, 0}, 3.0},
                           // A left femur 3 mm long (under 5 % of the ~95 mm body) below the synsacrum.
                           {"l_femur", {8, -30, -6}, {8, -27, -6}, 1.5},
                           // A right "femur" lying along the synsacrum's flank, touching it at its own middle.
                           {"r_femur", {-6, -45, 0}, {-6, -5, 0}, 1.5}};
  const auto j = place(rods);
  EXPECT_FALSE(j.at("l_hip").identifiable);
  EXPECT_NE(j.at("l_hip").reason.find("a fragment"), std::string::npos) << j.at("l_hip").reason;
  EXPECT_FALSE(j.at("l_knee").identifiable);
  EXPECT_NE(j.at("l_knee").reason.find("l_tibiotarsus not found"), std::string::npos) << j.at("l_knee").reason;
  EXPECT_FALSE(j.at("r_hip").identifiable);
  EXPECT_NE(j.at("r_hip").reason.find("at its middle"), std::string::npos) << j.at("r_hip").reason;
  // No cervical vertebrae and no neck bone: the neck joints are not placed, and say why.
  EXPECT_FALSE(j.at("neck_3").identifiable);
  EXPECT_NE(j.at("neck_3").reason.find("cervical_2 not found"), std::string::npos) << j.at("neck_3").reason;
}

}  // namespace
}  // namespace ivorybill::rig
