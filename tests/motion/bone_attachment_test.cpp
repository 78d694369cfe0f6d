// Bone attachment: the joint each bone mesh rides on, the fallback to ancestors when a cycle lacks the joint,
// unknown names, and bone meshes moved rigidly with their joint (known numbers, the synthetic cycle, a
// stretched joint that must not shear the bone).
#include "motion/bone_attachment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "synthetic_cycle.h"

namespace ivorybill::motion {
namespace {

using ::testing::HasSubstr;

TEST(BoneAttachment, EachBoneRidesOnTheJointThatTurnsIt) {
  EXPECT_EQ(bone_rig_joint("l_humerus"), "l_arm_turn");
  EXPECT_EQ(bone_rig_joint("r_humerus"), "r_arm_turn");
  EXPECT_EQ(bone_rig_joint("l_ulna"), "l_ulna");
  EXPECT_EQ(bone_rig_joint("l_radius"), "l_radius");
  EXPECT_EQ(bone_rig_joint("l_radioulna"), "l_ulna");  // a forearm in one piece rides on the ulna
  EXPECT_EQ(bone_rig_joint("r_carpometacarpus"), "r_carpometacarpus");
  EXPECT_EQ(bone_rig_joint("l_major_digit"), "l_major_digit");
  EXPECT_EQ(bone_rig_joint("r_alular_digit"), "r_alula");
  EXPECT_EQ(bone_rig_joint("l_coracoid"), "l_coracoid");
  EXPECT_EQ(bone_rig_joint("l_scapula"), "l_scapula");
  EXPECT_EQ(bone_rig_joint("furcula"), "furcula");
  EXPECT_EQ(bone_rig_joint("sternum"), "root");
  EXPECT_EQ(bone_rig_joint("thoracic_spine"), "root");
  EXPECT_EQ(bone_rig_joint("synsacrum"), "sacrum");
  EXPECT_EQ(bone_rig_joint("pygostyle"), "pygostyle");
  EXPECT_EQ(bone_rig_joint("skull"), "head");
  EXPECT_EQ(bone_rig_joint("neck"), "neck_1");
  EXPECT_EQ(bone_rig_joint("cervical_3"), "neck_3");
  EXPECT_EQ(bone_rig_joint("l_femur"), "l_hip");
  EXPECT_EQ(bone_rig_joint("l_tibiotarsus"), "l_knee");
  EXPECT_EQ(bone_rig_joint("r_tarsometatarsus"), "r_ankle");
  EXPECT_EQ(bone_rig_joint("l_toe_1"), "l_toe_1");
  EXPECT_EQ(bone_rig_joint("r_toe_4"), "r_toe_4");
  for (const char* unknown : {"l_feather", "x_humerus", "humerus", "cervical_0", "l_toe_5", ""})
    EXPECT_EQ(bone_rig_joint(unknown), "") << unknown;
}

TEST(BoneAttachment, FullRigUsesEveryBonesOwnJoint) {
  const MotionCycle c = rest_cycle(testing::bird_rig(), 2, 0.1);
  for (const char* bone :
       {"l_humerus", "l_ulna",     "l_radius", "l_carpometacarpus", "l_major_digit",     "l_alular_digit", "l_coracoid",
        "l_scapula", "furcula",    "sternum",  "thoracic_spine",    "synsacrum",         "pygostyle",      "skull",
        "neck",      "cervical_5", "r_femur",  "r_tibiotarsus",     "r_tarsometatarsus", "r_toe_1",        "r_toe_4"}) {
    const BoneAttachment a = attach_bone(bone, c);
    EXPECT_EQ(a.joint, bone_rig_joint(bone)) << bone;
    EXPECT_EQ(a.joint_index, c.index(a.joint)) << bone;
    EXPECT_FALSE(a.fallback) << bone;
    EXPECT_EQ(a.note, "") << bone;
  }
}

TEST(BoneAttachment, MissingJointsFallBackToTheNearestAncestorPresent) {
  MotionCycle c;
  c.period_s = 0.1;
  c.joints = {{"root", "", glm::dmat4(1.0)},
              {"sacrum", "root", glm::dmat4(1.0)},
              {"l_shoulder", "root", glm::dmat4(1.0)},
              {"l_elbow", "l_shoulder", glm::dmat4(1.0)}};
  c.world = {std::vector<glm::dmat4>(4, glm::dmat4(1.0))};
  const auto expect = [&](const std::string& bone, const std::string& joint) {
    const BoneAttachment a = attach_bone(bone, c);
    EXPECT_EQ(a.joint, joint) << bone;
    EXPECT_EQ(a.joint_index, c.index(joint)) << bone;
    EXPECT_TRUE(a.fallback) << bone;
    EXPECT_THAT(a.note, HasSubstr("no joint '" + bone_rig_joint(bone) + "'")) << bone;
  };
  expect("l_humerus", "l_shoulder");   // arm_turn -> shoulder
  expect("l_ulna", "l_elbow");         // ulna -> elbow
  expect("l_major_digit", "l_elbow");  // major_digit -> carpometacarpus -> wrist -> ulna -> elbow
  expect("l_coracoid", "root");        // coracoid -> root
  expect("l_toe_3", "sacrum");         // toe -> foot -> ankle -> knee -> hip -> sacrum
  expect("pygostyle", "sacrum");
  expect("skull", "root");  // head -> neck_5 ... neck_1 -> root
  expect("cervical_7", "root");
  expect("r_humerus", "root");  // r_arm_turn -> r_shoulder -> r_coracoid -> root
  const BoneAttachment unknown = attach_bone("l_feather", c);
  EXPECT_EQ(unknown.joint, "");
  EXPECT_EQ(unknown.joint_index, -1);
  EXPECT_THAT(unknown.note, HasSubstr("'l_feather'"));
  MotionCycle wing_only = c;
  wing_only.joints = {{"wing_base", "", glm::dmat4(1.0)}};
  EXPECT_EQ(attach_bone("l_humerus", wing_only).joint, "");
  EXPECT_THAT(attach_bone("l_humerus", wing_only).note, HasSubstr("nor any ancestor"));
}

TEST(BoneAttachment, MovedBoneFollowsItsJointRigidly) {
  // Joint at (10, 0, 0); at frame 1 turned 90 degrees about z and moved to (10, 5, 0).
  MotionCycle c;
  c.period_s = 0.1;
  const glm::dmat4 rest = glm::translate(glm::dmat4(1.0), glm::dvec3(10, 0, 0));
  const glm::dmat4 now = glm::translate(glm::dmat4(1.0), glm::dvec3(10, 5, 0)) *
                         glm::rotate(glm::dmat4(1.0), M_PI / 2, glm::dvec3(0, 0, 1));
  c.joints = {{"root", "", rest}};
  c.world = {{rest}, {now}};
  TriMesh bone;
  bone.vertices = {{12, 0, 0}, {10, 0, 3}, {9, 1, 0}};
  bone.triangles = {{0, 1, 2}};
  const TriMesh moved = moved_bone(bone, c, 1, 0);
  ASSERT_EQ(moved.vertices.size(), 3u);
  EXPECT_EQ(moved.triangles, bone.triangles);
  EXPECT_LT(glm::length(moved.vertices[0] - glm::dvec3(10, 7, 0)), 1e-12);
  EXPECT_LT(glm::length(moved.vertices[1] - glm::dvec3(10, 5, 3)), 1e-12);
  EXPECT_LT(glm::length(moved.vertices[2] - glm::dvec3(9, 4, 0)), 1e-12);
  EXPECT_LT(glm::length(moved_bone(bone, c, 0, 0).vertices[2] - bone.vertices[2]), 1e-12);  // rest stays
  // A stretched frame (X scaled 1.5) moves the bone the same: no shear, no stretch of bone.
  MotionCycle stretched = c;
  stretched.world[1][0][0] *= 1.5;
  const TriMesh s = moved_bone(bone, stretched, 1, 0);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LT(glm::length(s.vertices[i] - moved.vertices[i]), 1e-12);
  EXPECT_THROW(moved_bone(bone, c, 2, 0), InvalidInputError);
  EXPECT_THROW(moved_bone(bone, c, 0, 1), InvalidInputError);
}

TEST(BoneAttachment, MovedBoneOnTheSyntheticCycleKeepsJointLocalCoordinates) {
  const MotionCycle c = testing::synthetic_cycle(8, 0.1);
  const auto j = static_cast<std::size_t>(c.index("l_ulna"));
  // Points given in the ulna's local frame: at rest rest_world * q, at frame f world[f] * q.
  const std::vector<glm::dvec3> local = {{0, 0, 0}, {30, 0, 0}, {15, 2, -1}, {5, -3, 4}};
  TriMesh bone;
  for (const auto& q : local) bone.vertices.push_back(glm::dvec3(c.joints[j].rest_world * glm::dvec4(q, 1.0)));
  bone.triangles = {{0, 1, 2}, {0, 2, 3}};
  for (std::size_t f = 0; f < c.frame_count(); ++f) {
    const TriMesh m = moved_bone(bone, c, f, j);
    for (std::size_t i = 0; i < local.size(); ++i)
      EXPECT_LT(glm::length(m.vertices[i] - glm::dvec3(c.world[f][j] * glm::dvec4(local[i], 1.0))), 1e-9)
          << "frame " << f << " point " << i;
  }
}

}  // namespace
}  // namespace ivorybill::motion
