// estimate_joints on the tiny phantom's true bone labels (every bone present, cavities filled), named by
// landmarks: the wing joints' geometric centres near the truth with one scan; with the spread pose as second
// scan the functional (SCoRE / SARA) lines and the combined centres near the truth; a bone missing from the
// second scan; the joints placed by rules; bone lengths; the record's JSON; bad options.
#include "rig/joint_estimation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "phantom/bone_landmarks.h"
#include "phantom/phantom.h"
#include "phantom/true_bone_mask.h"
#include "rig/joint_truth_errors.h"

namespace ivorybill::rig {
namespace {

using phantom::true_bone_mask;

// The tiny phantom in both poses and the first pose's bones separated with a landmark in each (made once).
struct Poses {
  phantom::Phantom tucked, spread;
  BoneSeparationResult separation;
  std::map<std::string, glm::dvec3> truth;
  double voxel_mm = 0.0;
  Poses() {
    phantom::PhantomOptions po;
    po.preset = phantom::Preset::tiny;
    tucked = phantom::make_phantom(po);
    po.pose = phantom::Pose::spread;
    spread = phantom::make_phantom(po);
    std::vector<BoneSeed> seeds;
    for (const auto& [name, p] : phantom::bone_landmarks(tucked)) seeds.push_back({name, p});
    separation = separate_bones(true_bone_mask(tucked), std::nullopt, seeds);
    truth = truth_joint_centres(tucked.truth);
    const glm::dvec3 s = tucked.bones.geometry.spacing;
    voxel_mm = std::cbrt(s.x * s.y * s.z);  // 1.95 mm
  }
};
const Poses& poses() {
  static const Poses p;
  return p;
}

const std::vector<std::string> wing_joints = {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"};

TEST(JointEstimation, OneScanGivesGeometricCentresNearTheTruth) {
  const Poses& p = poses();
  const JointEstimation e = estimate_joints(p.separation, nullptr);
  EXPECT_FALSE(e.second_pose);
  int fitted = 0, identifiable = 0;
  for (const JointRecord& r : e.joints) {
    if (r.origin != JointOrigin::fitted) continue;
    ++fitted;
    ASSERT_TRUE(r.fit) << r.joint;
    EXPECT_FALSE(r.functional) << r.joint;
    // One scan: the reported centre is the geometric one.
    EXPECT_EQ(r.combined.identifiable, r.geometric.identifiable) << r.joint;
    EXPECT_EQ(r.combined.centre, r.geometric.centre) << r.joint;
    if (r.combined.identifiable) {
      ++identifiable;
      EXPECT_GT(r.combined.sd_mm(), 0.0) << r.joint;
      // Measured 1.1-1.9 mm (about a voxel of the tiny preset) on the true bone labels.
      EXPECT_LT(glm::length(r.combined.centre - p.truth.at(r.joint)), 4.0) << r.joint;
    } else {
      EXPECT_FALSE(r.combined.reason.empty()) << r.joint;
    }
  }
  EXPECT_EQ(fitted, 6);
  EXPECT_GE(identifiable, 4);
  EXPECT_TRUE(e.second_pose_centres().empty());
  ASSERT_TRUE(e.root);
  EXPECT_EQ(e.root_source, "centroid of the sternum piece");
  EXPECT_EQ(*e.root, p.separation.find("sternum")->centroid);
  EXPECT_EQ(e.rig_centres().size(), e.centres().size() + 1);
}

TEST(JointEstimation, TwoPosesGiveFunctionalLinesAndCombinedCentresNearTheTruth) {
  const Poses& p = poses();
  const LabelMap second = true_bone_mask(p.spread);
  const JointEstimation e = estimate_joints(p.separation, &second);
  ASSERT_TRUE(e.second_pose);
  const nlohmann::json t = joint_errors_against_truth(e, p.truth, p.voxel_mm)["joints"];
  for (const std::string name : {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow"}) {
    const JointRecord* r = e.find(name);
    ASSERT_TRUE(r && r->functional) << name;
    const FunctionalEstimate& f = *r->functional;
    // Two poses: one relative rotation, its axis a line; not a point.
    EXPECT_TRUE(f.ran) << name << ": " << f.estimate.reason;
    ASSERT_TRUE(f.line_direction) << name;
    EXPECT_FALSE(f.estimate.identifiable) << name;
    EXPECT_EQ(f.estimate.method, name.find("shoulder") != std::string::npos ? "score" : "sara") << name;
    EXPECT_GT(f.sd_across_mm, 0.0) << name;
    // The line passes the true centre within 1.5 voxels.
    EXPECT_LT(t[name]["functional"]["line_distance_voxels"].get<double>(), 1.5) << name << t[name].dump(1);
    // Combined: within 1.5 voxels (tiny: 1.95 mm voxels), and the error within 3.5 sd.
    ASSERT_TRUE(r->combined.identifiable) << name << ": " << r->combined.reason;
    EXPECT_EQ(r->combined.method, "combined");
    EXPECT_LT(t[name]["combined"]["error_voxels"].get<double>(), 1.5) << name << t[name].dump(1);
    EXPECT_LT(t[name]["combined"]["error_over_sd"].get<double>(), 3.5) << name;
    EXPECT_EQ(r->combination["inputs"], nlohmann::json({"geometric", f.estimate.method})) << name;
  }
  // The torso, humeri and forearms found in the second scan (the tiny preset's 2 mm voxels leave the hands too
  // few points to be told from their neighbours); each centre carried there by its parent bone lies near the
  // spread pose's true centre (the shoulder by the torso's motion, the elbow by the humerus's).
  for (const std::string link : {"sternum", "l_humerus", "r_humerus", "l_radius+l_ulna", "r_radius+r_ulna"}) {
    ASSERT_TRUE(e.second_pose->bone(link)) << link;
    EXPECT_TRUE(e.second_pose->bone(link)->ok) << link << ": " << e.second_pose->bone(link)->reason;
  }
  const auto spread_truth = truth_joint_centres(p.spread.truth);
  const auto carried = e.second_pose_centres();
  for (const std::string name : {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow"}) {
    ASSERT_TRUE(carried.count(name)) << name;
    EXPECT_LT(glm::length(carried.at(name) - spread_truth.at(name)), 2.0 * p.voxel_mm) << name;
  }
}

TEST(JointEstimation, ABoneMissingInTheSecondPoseLeavesTheGeometricCentre) {
  const Poses& p = poses();
  const LabelMap second = true_bone_mask(p.spread, {"l_humerus"});
  const JointEstimation e = estimate_joints(p.separation, &second, {}, {}, "spread.nrrd");
  for (const std::string name : {"l_shoulder", "l_elbow"}) {
    const JointRecord* r = e.find(name);
    ASSERT_TRUE(r && r->functional) << name;
    EXPECT_FALSE(r->functional->ran) << name;
    const std::string& reason = r->functional->estimate.reason;
    EXPECT_EQ(reason.rfind(name + ": functional", 0), 0u) << reason;
    EXPECT_NE(reason.find("l_humerus not found in spread.nrrd"), std::string::npos) << reason;
    // The geometric estimate stands.
    EXPECT_EQ(r->combined.centre, r->geometric.centre) << name;
    EXPECT_EQ(r->combination["inputs"], nlohmann::json({"geometric"})) << name;
  }
  EXPECT_TRUE(e.find("r_shoulder")->functional->ran);  // the right side is unaffected
  EXPECT_TRUE(e.find("r_shoulder")->functional->line_direction);
}

// A joint whose geometric fit gave no centre and whose two poses give a line (along z through x = 12): a hinge takes
// its place along the line from the bone-end prior, the midpoint of the bones' closest ends (x = 10 and 15); a ball
// does not (the closest ends of the humerus and the torso are no shoulder: on noise seed 6 of the sample that put
// the left shoulder 24 voxels off with an sd of 3 mm) and is reported without a centre, with its reason.
TEST(JointEstimation, OnlyAHingeTakesTheBoneEndPriorAlongItsFunctionalAxis) {
  BoneSeparationResult separation;
  for (const auto& [name, x] : {std::pair<std::string, double>{"parent", 0.0}, {"child", 25.0}}) {
    SeparatedBone b;
    b.name = name;
    b.centroid = {x, 0.0, 0.0};
    b.main_axis = {1.0, 0.0, 0.0};
    b.length_mm = 20.0;
    separation.bones.push_back(b);
  }
  JointRecord r;
  r.joint = "l_elbow";
  r.geometric.joint = r.joint;
  r.geometric.method = "end_cap_sphere";
  r.geometric.reason = "no complete end cap";
  r.geometric.covariance = glm::dmat3(unidentified_variance_mm2);
  FunctionalEstimate f;
  f.ran = true;
  f.parent_moved = {"parent"};
  f.child_moved = {"child"};
  f.line_direction = glm::dvec3(0.0, 0.0, 1.0);
  f.estimate.joint = r.joint;
  f.estimate.method = "sara";
  f.estimate.centre = {12.0, 0.0, 6.0};
  f.estimate.covariance = glm::dmat3(0.25);
  f.estimate.covariance[2][2] = unidentified_variance_mm2;
  r.functional = f;

  r.kind = JointKind::hinge;
  JointRecord hinge = r;
  EXPECT_EQ(combine_joint_estimates(hinge, separation), "");
  ASSERT_TRUE(hinge.combined.identifiable) << hinge.combined.reason;
  EXPECT_EQ(hinge.combined.method, "combined (functional axis, bone-end prior along it)");
  EXPECT_EQ(hinge.combination["inputs"], nlohmann::json({"geometric", "sara", "bone-end prior along the axis"}));
  EXPECT_NEAR(hinge.combined.centre.x, 12.0, 0.01);  // across the line: the line's
  EXPECT_NEAR(hinge.combined.centre.z, 0.0, 0.01);   // along it: the prior's
  EXPECT_NEAR(hinge.combined.sd_mm(), 3.0, 0.01);

  r.kind = JointKind::ball;
  r.joint = r.geometric.joint = r.functional->estimate.joint = "l_shoulder";
  combine_joint_estimates(r, separation);
  EXPECT_FALSE(r.combined.identifiable);
  EXPECT_EQ(r.combined.reason.rfind("l_shoulder: ", 0), 0u) << r.combined.reason;
  EXPECT_EQ(r.combination["inputs"], nlohmann::json({"geometric", "sara"}));
  EXPECT_FALSE(r.functional->bone_end_prior);
}

// The joints placed by rules (rule_joints.h): every bone is there, so every joint is placed, and each says how.
TEST(JointEstimation, RuleJointsOnTrueBones) {
  const Poses& p = poses();
  const JointEstimation e = estimate_joints(p.separation, nullptr);
  const double voxel = p.voxel_mm;
  int rules = 0;
  for (const JointRecord& r : e.joints) {
    if (r.origin != JointOrigin::rule) continue;
    ++rules;
    EXPECT_EQ(r.kind_name(), "rule");
    EXPECT_FALSE(r.fit || r.functional) << r.joint;
    ASSERT_TRUE(r.combined.identifiable) << r.joint << ": " << r.combined.reason;
    EXPECT_FALSE(r.combined.method.empty()) << r.joint;
    ASSERT_TRUE(p.truth.count(r.joint)) << r.joint;
    // Measured 0.2-6.4 voxels (the toe tips, below the resolution, are the worst) ...
    const double err = glm::length(r.combined.centre - p.truth.at(r.joint));
    EXPECT_LT(err, (r.joint == "neck_1" || r.joint == "sacrum" ? 9.0 : 7.0) * voxel) << r.joint;
  }
  // ... and 7.3 and 8.2 voxels for neck_1 and the sacrum: the true mask holds the column in one piece, which the
  // landmarks split where their floods meet, not at the vertebral joints.
  EXPECT_EQ(rules, 37);  // 5 neck joints, head, sacrum, tail base, 3 end sites; 13 per side
  // Joints between separate bones that meet (or, across a gap, at the child's end), and the knees at the femur's
  // condyles: measured 0.2-0.9 voxel.
  for (const std::string name :
       {"neck_2", "neck_3", "neck_4", "neck_5", "head", "tail_base", "l_hip", "r_hip", "l_knee", "r_knee"})
    EXPECT_LT(glm::length(e.find(name)->combined.centre - p.truth.at(name)), 1.0 * voxel) << name;
}

TEST(JointEstimation, BoneLengthsAreTheDistancesBetweenCombinedCentres) {
  const Poses& p = poses();
  const JointEstimation e = estimate_joints(p.separation, nullptr);
  const std::vector<BoneLength> lengths = e.bone_lengths();
  ASSERT_FALSE(lengths.empty());
  for (const BoneLength& b : lengths) {
    const glm::dvec3 a = e.find(b.from)->combined.centre, z = e.find(b.to)->combined.centre;
    EXPECT_NEAR(b.length_mm, glm::length(z - a), 1e-9) << b.bone;
    EXPECT_GT(b.sd_mm, 0.0) << b.bone;
    // Within 10 % of the truth's joint-to-joint distance on the tiny preset's 2 mm voxels.
    const double t = glm::length(p.truth.at(b.to) - p.truth.at(b.from));
    EXPECT_NEAR(b.length_mm, t, 0.1 * t) << b.bone;
  }
}

TEST(JointEstimation, JsonHasEveryJointWithCentreNullWhenNotIdentifiable) {
  const Poses& p = poses();
  const LabelMap second = true_bone_mask(p.spread, {"r_carpometacarpus"});
  const JointEstimation e = estimate_joints(p.separation, &second);
  const nlohmann::json j = e.to_json();
  ASSERT_EQ(j["joints"].size(), e.joints.size());
  for (const JointRecord& r : e.joints) {
    const nlohmann::json& x = j["joints"][r.joint];
    EXPECT_EQ(x["kind"], r.kind_name()) << r.joint;
    EXPECT_EQ(x["centre"].is_null(), !r.combined.identifiable) << r.joint;
    EXPECT_EQ(x["centre"], x["combined"]["centre"]) << r.joint;
    EXPECT_EQ(x["functional"].is_null(), r.origin == JointOrigin::rule) << r.joint;
    EXPECT_EQ(j["fits"].contains(r.joint), r.origin == JointOrigin::fitted) << r.joint;
  }
  // A functional fit not run says why and determines nothing; one that ran carries its bones' registrations.
  const nlohmann::json& missing = j["joints"]["r_wrist"]["functional"];
  EXPECT_EQ(missing["determined"], "nothing");
  EXPECT_NE(missing["reason"].get<std::string>().find("r_carpometacarpus"), std::string::npos) << missing.dump(1);
  const nlohmann::json& line = j["joints"]["l_elbow"]["functional"];
  EXPECT_EQ(line["determined"], "line");
  EXPECT_EQ(line["details"]["parent_bone"], "l_humerus");
  EXPECT_EQ(line["details"]["child_bone"], "l_radius+l_ulna");
  EXPECT_TRUE(line["details"].contains("sara"));
  EXPECT_EQ(j["bone_lengths"].size(), e.bone_lengths().size());
}

TEST(JointEstimation, InvalidOptionsAreConfigErrorsNamingTheField) {
  const Poses& p = poses();
  JointEstimationOptions o;
  o.combine_sd_floor_mm = -1.0;
  try {
    estimate_joints(p.separation, nullptr, o);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("combine_sd_floor_mm -1"), std::string::npos) << e.what();
  }
  o = {};
  o.registration_max_rms_mm = 0.0;
  EXPECT_THROW(estimate_joints(p.separation, nullptr, o), ConfigError);
  o = {};
  o.geometric.ball_patch.contact_mm = -1.0;
  EXPECT_THROW(estimate_joints(p.separation, nullptr, o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::rig
