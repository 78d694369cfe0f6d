// The bones that carry skin weight, from a rig (aims, rigid limits) and from a cycle (children, rays, rigidity
// from the frames): which joints get a bone, where it ends, and why the others do not.
#include "motion/skin_bones.h"

#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "synthetic_cycle.h"

namespace ivorybill::motion {
namespace {

using ::testing::HasSubstr;

const SkinBone* find_bone(const std::vector<SkinBone>& bones, const std::string& joint) {
  const auto it = std::find_if(bones.begin(), bones.end(), [&](const SkinBone& b) { return b.joint == joint; });
  return it == bones.end() ? nullptr : &*it;
}

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol = 1e-9) {
  EXPECT_NEAR(glm::length(a - b), 0.0, tol)
      << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y << ", " << b.z << ")";
}

TEST(SkinBones, RigJointsCarryTheirBonesToTheirAims) {
  const rig::Rig rig = testing::bird_rig();
  std::vector<std::string> notes;
  const std::vector<SkinBone> bones = skin_bones(rig, {}, &notes);
  auto centre = [&](const std::string& j) { return rig.joint(j).centre; };
  for (const char* s : {"l_", "r_"}) {
    const std::string p = s;
    for (const auto& [joint, end] : std::vector<std::pair<std::string, std::string>>{
             {p + "coracoid", p + "shoulder"},
             {p + "scapula", p + "shoulder"},
             {p + "shoulder", p + "arm_turn"},
             {p + "arm_turn", p + "elbow"},
             {p + "ulna", p + "wrist"},
             {p + "wrist", p + "major_digit"},  // the carpometacarpus is fixed to the wrist and in line with it
             {p + "major_digit", p + "wingtip"},
             {p + "alula", p + "alula_tip"},
             {p + "hip", p + "knee"},
             {p + "knee", p + "ankle"},
             {p + "ankle", p + "foot"},
             {p + "toe_2", p + "toe_2_tip"}}) {
      const SkinBone* b = find_bone(bones, joint);
      ASSERT_NE(b, nullptr) << joint;
      expect_near(b->start, centre(joint));
      expect_near(b->end, centre(end));
    }
    for (const char* none : {"elbow", "radius", "carpometacarpus", "wingtip", "alula_tip", "foot", "toe_2_tip"})
      EXPECT_EQ(find_bone(bones, p + none), nullptr) << p + none;
  }
  for (const auto& [joint, end] : std::vector<std::pair<std::string, std::string>>{{"sacrum", "pygostyle"},
                                                                                   {"pygostyle", "tail_tip"},
                                                                                   {"neck_1", "neck_2"},
                                                                                   {"neck_5", "head"},
                                                                                   {"head", "bill_tip"}}) {
    const SkinBone* b = find_bone(bones, joint);
    ASSERT_NE(b, nullptr) << joint;
    expect_near(b->end, centre(end));
  }
  // The root's bone: the trunk's axis (its X, anterior) as far forward as its farthest child, the furcula's apex
  // 47 mm ahead of the root.
  const SkinBone* root = find_bone(bones, "root");
  ASSERT_NE(root, nullptr);
  expect_near(root->end, centre("root") + 47.0 * rig.axes.anterior, 1e-6);
  EXPECT_EQ(find_bone(bones, "tail_tip"), nullptr);
  EXPECT_EQ(find_bone(bones, "bill_tip"), nullptr);
  // Every joint without a bone says why.
  EXPECT_EQ(bones.size() + notes.size(), rig.joints.size());
  const std::string all = fmt::format("{}", fmt::join(notes, "\n"));
  EXPECT_THAT(all, HasSubstr("joint 'l_radius' carries no skin weight of its own: its segment is l_ulna's"));
  EXPECT_THAT(all, HasSubstr("joint 'l_elbow' carries no skin weight of its own: its segment is l_ulna's"));
  EXPECT_THAT(all, HasSubstr("'l_carpometacarpus' carries no skin weight of its own: rigid on l_wrist"));
  EXPECT_THAT(all, HasSubstr("'l_foot' carries no skin weight of its own: no child lies ahead"));
}

TEST(SkinBones, ExcludedJointsCarryNothing) {
  SkinBoneOptions options;
  options.exclude = {"l_arm_turn", "root"};
  std::vector<std::string> notes;
  const std::vector<SkinBone> bones = skin_bones(testing::bird_rig(), options, &notes);
  EXPECT_EQ(find_bone(bones, "l_arm_turn"), nullptr);
  EXPECT_EQ(find_bone(bones, "root"), nullptr);
  EXPECT_NE(find_bone(bones, "r_arm_turn"), nullptr);
  EXPECT_THAT(fmt::format("{}", fmt::join(notes, "\n")),
              HasSubstr("'root' carries no skin weight of its own: excluded"));
}

TEST(SkinBones, TrunkSurfacePointsComeFromTheTrunksBonesOnTheirJoints) {
  const MotionCycle cycle = testing::synthetic_cycle(6);
  auto sphere_of = [](int n, double x) {
    TriMesh m;
    for (int k = 0; k < n; ++k) m.vertices.push_back({x, 0.1 * k, 0.0});
    return m;
  };
  const TriMesh sternum = sphere_of(1000, 1.0), synsacrum = sphere_of(50, 2.0), humerus = sphere_of(300, 3.0),
                pebble = sphere_of(300, 4.0);
  const std::vector<std::pair<std::string, const TriMesh*>> meshes = {
      {"sternum", &sternum}, {"synsacrum", &synsacrum}, {"l_humerus", &humerus}, {"pebble", &pebble}};
  const std::vector<SkinBone> segments = skin_bones(cycle);
  const std::vector<SkinBone> points = trunk_surface_points(meshes, cycle, {}, 200);
  std::size_t on_root = 0, on_sacrum = 0;
  for (const SkinBone& p : points) {
    EXPECT_EQ(p.start, p.end);
    if (p.joint == "root") {
      ++on_root;
      EXPECT_EQ(p.start.x, 1.0) << "a sternum vertex";
    } else {
      EXPECT_EQ(p.joint, "sacrum");
      ++on_sacrum;
      EXPECT_EQ(p.start.x, 2.0) << "a synsacrum vertex";
    }
  }
  EXPECT_EQ(on_root, 200u);   // every fifth of 1000
  EXPECT_EQ(on_sacrum, 50u);  // fewer than the limit: all of them
  EXPECT_TRUE(trunk_surface_points(meshes, cycle, {}, 0).empty());
  EXPECT_TRUE(trunk_surface_points({{"sternum", nullptr}}, cycle, {}, 200).empty());
  // A "sternum" lying along the left humerus (a misnamed wing bone) gives no points: its nearest bone is a
  // limb's. One along the trunk's own bone keeps them.
  const SkinBone* humerus_bone = find_bone(segments, "l_shoulder");
  const SkinBone* trunk_bone = find_bone(segments, "root");
  ASSERT_NE(humerus_bone, nullptr);
  ASSERT_NE(trunk_bone, nullptr);
  auto along = [](const SkinBone& b) {
    TriMesh m;
    for (int k = 1; k < 20; ++k) m.vertices.push_back(b.start + (k / 20.0) * (b.end - b.start));
    return m;
  };
  const TriMesh on_humerus = along(*humerus_bone), on_trunk = along(*trunk_bone);
  EXPECT_TRUE(trunk_surface_points({{"sternum", &on_humerus}}, cycle, segments, 200).empty());
  EXPECT_EQ(trunk_surface_points({{"sternum", &on_trunk}}, cycle, segments, 200).size(), 19u);
}

TEST(SkinBones, CycleBonesFollowChildrenRaysAndTheFramesRigidity) {
  const MotionCycle cycle = testing::synthetic_cycle(6);
  const rig::Rig rig = testing::bird_rig();
  std::vector<std::string> notes;
  const std::vector<SkinBone> bones = skin_bones(cycle, {}, &notes);
  EXPECT_EQ(bones.size() + notes.size(), cycle.joints.size());
  auto centre = [&](const std::string& j) { return glm::dvec3(cycle.joints[cycle.index(j)].rest_world[3]); };
  // Every joint of the synthetic cycle turns, so nothing merges: the wrist ends at the carpometacarpus.
  for (const auto& [joint, end] : std::vector<std::pair<std::string, std::string>>{
           {"l_shoulder", "l_arm_turn"},
           {"l_ulna", "l_wrist"},
           {"l_wrist", "l_carpometacarpus"},
           {"l_carpometacarpus", "l_major_digit"},
           {"l_scapula", "l_shoulder"},  // no children: the shoulder lies on its X ray
           {"l_patagium_1", "l_patagium_2"}}) {
    const SkinBone* b = find_bone(bones, joint);
    ASSERT_NE(b, nullptr) << joint;
    expect_near(b->start, centre(joint));
    expect_near(b->end, centre(end));
  }
  EXPECT_EQ(find_bone(bones, "l_elbow"), nullptr);
  EXPECT_EQ(find_bone(bones, "l_radius"), nullptr);
  EXPECT_EQ(find_bone(bones, "l_wingtip"), nullptr);
  // The root's trunk bone matches the rig's.
  const SkinBone* root = find_bone(bones, "root");
  ASSERT_NE(root, nullptr);
  expect_near(root->end, rig.joint("root").centre + 47.0 * rig.axes.anterior, 1e-6);

  // A cycle that never moves: every joint is rigid, and bones in line merge (humerus, hand).
  const MotionCycle still = rest_cycle(rig, 3, 0.1);
  const std::vector<SkinBone> merged = skin_bones(still);
  const SkinBone* shoulder = find_bone(merged, "l_shoulder");
  ASSERT_NE(shoulder, nullptr);
  expect_near(shoulder->end, rig.joint("l_elbow").centre, 1e-9);
  EXPECT_EQ(find_bone(merged, "l_arm_turn"), nullptr);
  const SkinBone* wrist = find_bone(merged, "l_wrist");
  ASSERT_NE(wrist, nullptr);
  expect_near(wrist->end, rig.joint("l_major_digit").centre, 1e-9);
}

}  // namespace
}  // namespace ivorybill::motion
