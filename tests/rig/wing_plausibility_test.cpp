// The last check on a wing's fitted centres: a humerus or radius shorter than a twentieth of the body withdraws the
// wing from that span on.
#include "rig/wing_plausibility.h"

#include <gtest/gtest.h>

namespace ivorybill::rig {
namespace {

CentreEstimate at(const std::string& joint, const glm::dvec3& c) {
  CentreEstimate e;
  e.joint = joint;
  e.identifiable = true;
  e.centre = c;
  e.covariance = glm::dmat3(0.36);
  return e;
}

// A wing of the sample phantom's proportions (humerus 66 mm, radius 70 mm; body 198 mm) on each side.
std::vector<CentreEstimate> wings() {
  std::vector<CentreEstimate> out;
  for (double side : {1.0, -1.0}) {
    const std::string s = side > 0 ? "l_" : "r_";
    out.push_back(at(s + "shoulder", {side * 30.0, 0.0, 0.0}));
    out.push_back(at(s + "elbow", {side * 96.0, 0.0, 0.0}));
    out.push_back(at(s + "wrist", {side * 96.0, 0.0, 70.0}));
  }
  return out;
}

std::vector<CentreEstimate*> pointers(std::vector<CentreEstimate>& v) {
  std::vector<CentreEstimate*> out;
  for (auto& e : v) out.push_back(&e);
  return out;
}

TEST(WingPlausibility, WingsOfBirdProportionsAreKept) {
  auto w = wings();
  EXPECT_TRUE(withdraw_implausible_wings(pointers(w), 198.0).empty());
  for (const auto& e : w) EXPECT_TRUE(e.identifiable) << e.joint;
}

TEST(WingPlausibility, AHumerusOfAFewMillimetresWithdrawsTheWingAndNamesTheSpan) {
  auto w = wings();
  w[1].centre = {34.5, 0.0, 0.0};  // the left elbow 4.5 mm from the shoulder: a fragment named humerus
  const auto warnings = withdraw_implausible_wings(pointers(w), 198.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("l_elbow lies 4.5 mm from l_shoulder"), std::string::npos) << warnings[0];
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(w[k].identifiable) << w[k].joint;
    EXPECT_NE(w[k].reason.find("a humerus shorter than 5 % of the body length (9.9 mm)"), std::string::npos)
        << w[k].reason;
    EXPECT_GE(w[k].sd_mm(), 1e3);
  }
  EXPECT_EQ(w[0].reason.rfind("l_shoulder: withdrawn with the wing", 0), 0u) << w[0].reason;
  for (int k = 3; k < 6; ++k) EXPECT_TRUE(w[k].identifiable) << w[k].joint;  // the other wing stands
}

TEST(WingPlausibility, AShortRadiusKeepsTheShoulderAndAnUnfittedJointBreaksNoSpan) {
  auto w = wings();
  w[5].centre = w[4].centre + glm::dvec3(0.0, 3.0, 0.0);  // right radius 3 mm
  w[1].identifiable = false;                              // left elbow not fitted: no span to judge
  w[1].reason = "l_elbow: not fitted";
  withdraw_implausible_wings(pointers(w), 198.0);
  EXPECT_TRUE(w[0].identifiable);
  EXPECT_TRUE(w[2].identifiable);
  EXPECT_EQ(w[1].reason, "l_elbow: not fitted");
  EXPECT_TRUE(w[3].identifiable);  // right shoulder
  EXPECT_FALSE(w[4].identifiable);
  EXPECT_FALSE(w[5].identifiable);
  EXPECT_NE(w[5].reason.find("a radius shorter than"), std::string::npos) << w[5].reason;
}

}  // namespace
}  // namespace ivorybill::rig
