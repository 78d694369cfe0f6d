// Names measured against true bone labels on a grid of four voxels: right, wrong and unverified, and the names
// that stand for several true bones (a neck not split into its vertebrae, a forearm in one piece).
#include <gtest/gtest.h>

#include "core/error.h"
#include "rig/naming_truth_errors.h"

namespace ivorybill::rig {
namespace {

// Four voxels in a row, separated with `labels` (0 = none) and `names` (label order), against `truth`.
NamingCheck check(const std::vector<std::uint8_t>& labels, const std::vector<std::string>& names,
                  const std::vector<std::uint8_t>& truth) {
  BoneSeparationResult sep;
  sep.labels.geometry.dims = {4, 1, 1};
  sep.labels.voxels = labels;
  for (std::size_t i = 0; i < names.size(); ++i) {
    SeparatedBone b;
    b.label = static_cast<std::uint8_t>(i + 1);
    b.name = names[i];
    sep.bones.push_back(b);
  }
  LabelMap t;
  t.geometry.dims = {4, 1, 1};
  t.voxels = truth;
  return check_names_against_truth(sep, t, {{1, "l_radius"}, {2, "l_ulna"}, {3, "r_ulna"}, {4, "cervical_2"}});
}

TEST(NamingTruthErrors, ANameIsRightWhenMostOfItsVoxelsLieInThatBone) {
  const NamingCheck c = check({1, 1, 2, 2}, {"l_radius", "l_radius"}, {1, 1, 2, 2});
  EXPECT_EQ(c.right.size(), 1u);
  ASSERT_EQ(c.wrong.size(), 1u);
  EXPECT_EQ(c.wrong[0].name, "l_radius");
  EXPECT_EQ(c.wrong[0].truth, "l_ulna");
  EXPECT_DOUBLE_EQ(c.wrong[0].fraction, 1.0);
  EXPECT_EQ(c.to_json()["named"], 2);
}

TEST(NamingTruthErrors, ARadioulnaIsRightOnItsSidesRadiusOrUlnaAndANeckOnItsVertebrae) {
  const NamingCheck c = check({1, 2, 3, 4}, {"l_radioulna", "l_radioulna", "r_radioulna", "neck"}, {1, 2, 2, 4});
  ASSERT_EQ(c.right.size(), 3u);
  ASSERT_EQ(c.wrong.size(), 1u);  // the right side's radioulna lies in the left ulna
  EXPECT_EQ(c.wrong[0].name, "r_radioulna");
  EXPECT_EQ(c.wrong[0].truth, "l_ulna");
}

TEST(NamingTruthErrorsBadInput, TruthThatMissesEveryBoneIsRefused) {
  BoneSeparationResult sep;
  sep.labels.geometry.dims = {1, 1, 1};
  sep.labels.voxels = {1};
  SeparatedBone b;
  b.label = 1;
  b.name = "l_ulna";
  sep.bones.push_back(b);
  LabelMap t;
  t.geometry.dims = {1, 1, 1};
  t.geometry.origin = glm::dvec3(100.0);
  t.voxels = {2};
  EXPECT_THROW(check_names_against_truth(sep, t, {{2, "l_ulna"}}), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::rig
