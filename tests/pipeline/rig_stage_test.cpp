// The rig stage's outputs on the tiny phantom's true bone labels (every bone present, cavities filled):
// bones.json, bones.seg.nrrd and the bone meshes, joints.json with unidentifiable joints written with centre
// null, the markups, the metrics; with the spread pose as second scan the functional entries, the second
// pose's outputs and rig.json with a root from the torso and mirroring; bad second-pose input. The numbers of
// the estimates themselves are tested on the library's entry point (tests/rig/joint_estimation_test.cpp).
#include <gtest/gtest.h>

#include <map>

#include "core/error.h"
#include "io/mesh_writer.h"
#include "io/nrrd.h"
#include "io/slicer_markups.h"
#include "rig/naming_truth_errors.h"
#include "rig_stage_support.h"
#include "support/test_support.h"
#include "surface/mesh_metrics.h"
#include "volume/bone_cavity_fill.h"

namespace ivorybill::pipeline {
namespace {

using rig_test::run_rig;
using rig_test::StageRun;

// The tiny phantom in both poses, shared by the tests of this file (made once: ~1.3 s).
struct Poses {
  phantom::Phantom tucked, spread;
  ivorybill::testing::ScratchDir dir;
  Poses() {
    phantom::PhantomOptions po;
    po.preset = phantom::Preset::tiny;
    tucked = phantom::make_phantom(po);
    po.pose = phantom::Pose::spread;
    spread = phantom::make_phantom(po);
    write_file_atomic(dir / "truth.json", tucked.truth.dump());
    rig_test::write_bone_landmarks(tucked, dir / "tucked.mrk.json");
    rig_test::write_true_bone_scan(spread, dir / "spread.nrrd");
    rig_test::write_true_bone_scan(spread, dir / "spread_no_l_humerus.nrrd", {"l_humerus"});
  }
  std::map<std::string, OptionValue> two_pose_options(const std::string& scan = "spread.nrrd") const {
    return {{"landmarks", (dir / "tucked.mrk.json").string()}, {"second_pose", (dir / scan).string()}};
  }
};
// Joints of the fit table (shoulders, elbows, wrists); the others are placed by rules (rule_joints.h).
int fitted_joints(const nlohmann::json& joints) {
  int n = 0;
  for (const auto& [name, j] : joints["joints"].items()) n += j["kind"] != "rule";
  return n;
}

const Poses& poses() {
  static const Poses p;
  return p;
}

TEST(RigStage, TinyPhantomTrueBonesGiveWingCentresNearTheTruth) {
  ivorybill::testing::ScratchDir dir;
  const Poses& p = poses();
  const LabelMap mask = rig_test::true_bone_mask(p.tucked);
  // Automatic naming: whatever is not found is listed with centre null and a reason.
  {
    const StageRun a = run_rig(mask, p.dir / "truth.json", dir / "auto");
    const auto joints = nlohmann::json::parse(read_file(dir / "auto" / "joints.json"));
    ASSERT_EQ(fitted_joints(joints), 6);
    for (const auto& [name, j] : joints["joints"].items())
      EXPECT_EQ(j["centre"].is_null(), !j["identifiable"].get<bool>()) << name;
    EXPECT_EQ(a.metrics["bones_found"].get<int>(),
              nlohmann::json::parse(read_file(dir / "auto" / "bones.json"))["bones"].size());
  }
  const StageRun r =
      run_rig(mask, p.dir / "truth.json", dir / "run", {{"landmarks", (p.dir / "tucked.mrk.json").string()}});
  EXPECT_GE(r.metrics["bones_named"].get<int>(), 30) << r.metrics.dump(1);
  const auto joints = nlohmann::json::parse(read_file(dir / "run" / "joints.json"));
  EXPECT_EQ(joints["units"], "mm");
  ASSERT_EQ(fitted_joints(joints), 6);
  int identifiable = 0;
  for (const auto& [name, j] : joints["joints"].items()) {
    if (j["kind"] == "rule") {
      if (j["identifiable"].get<bool>()) ++identifiable;
      continue;  // rule joints: RigStage.RuleJointsOnTrueBones
    }
    // One scan: the reported centre is the geometric one; no functional estimate.
    EXPECT_TRUE(j["functional"].is_null()) << name;
    EXPECT_EQ(j["centre"], j["geometric"]["centre"]) << name;
    if (j["identifiable"].get<bool>()) {
      ++identifiable;
      ASSERT_TRUE(j["centre"].is_array()) << name;
      EXPECT_GT(j["sd_mm"].get<double>(), 0.0) << name;
      EXPECT_TRUE(r.metrics["truth"]["joints"][name].contains("error_mm")) << name;
    } else {
      EXPECT_TRUE(j["centre"].is_null()) << name;
      EXPECT_FALSE(j["reason"].get<std::string>().empty()) << name;
    }
  }
  EXPECT_EQ(identifiable, r.metrics["joints_identifiable"].get<int>());
  EXPECT_GE(identifiable, 4) << joints.dump(1);
  EXPECT_NE(r.metrics["functional_fits"].get<std::string>().find("one scan only"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "joints.mrk.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "bones.json"));
  // The label map as a Slicer segmentation, and each bone's surface: its enclosed volume that of its voxels.
  const auto bones = nlohmann::json::parse(read_file(dir / "run" / "bones.json"));
  std::map<std::string, std::string> kv;
  for (const auto& [k, v] : io::parse_nrrd_header(dir / "run" / "bones.seg.nrrd").key_values) kv[k] = v;
  for (const auto& b : bones["bones"]) {
    if (b["name"] != "l_humerus") continue;
    const std::string label = std::to_string(b["label"].get<int>());
    bool listed = false;
    for (int i = 0; kv.count("Segment" + std::to_string(i) + "_Name"); ++i)
      listed |= kv["Segment" + std::to_string(i) + "_Name"] == "l_humerus" &&
                kv["Segment" + std::to_string(i) + "_LabelValue"] == label;
    EXPECT_TRUE(listed) << "l_humerus is no segment of bones.seg.nrrd with label " << label;
    const TriMesh mesh = io::read_mesh(dir / "run" / "bones" / "l_humerus.vtp");
    EXPECT_NEAR(surface::mesh_signed_volume_mm3(mesh), b["volume_mm3"].get<double>(),
                0.25 * b["volume_mm3"].get<double>());
  }
}

// rig.separation_mask: auto separates both the thresholded bone (bone_mask's material) and the solid bone (all of
// bone_mask) and keeps the one whose wings have more named bones. Here the wings' long bones are all interior (as a
// thin cortex around marrow that the thresholded bone loses): auto keeps the solid bone, and finds more joints.
TEST(RigStage, AutoSeparatesTheBoneWhoseWingsHaveMoreNamedBones) {
  ivorybill::testing::ScratchDir dir;
  const Poses& p = poses();
  LabelMap mask = rig_test::true_bone_mask(p.tucked);
  const std::map<int, std::string> names = rig::truth_bone_names(p.tucked.truth);
  for (std::size_t v = 0; v < mask.voxels.size(); ++v) {
    const auto it = names.find(p.tucked.bones.voxels[v]);
    if (it == names.end()) continue;
    for (const char* bone : {"humerus", "radius", "ulna", "carpometacarpus"})
      if (it->second.find(bone) != std::string::npos) mask.voxels[v] = volume::kBoneInterior;
  }
  const auto named = [&](const std::string& run, const std::string& bone) {
    const auto doc = nlohmann::json::parse(read_file(dir / run / "bones.json"));
    for (const auto& b : doc["bones"])
      if (b["name"] == bone) return true;
    return false;
  };
  // Both separated with the same options, so that only the bone differs.
  std::map<std::string, OptionValue> set = {{"solid_thickness_jump_ratio", 0.7}, {"solid_bend_turn_deg", 0.0}};
  const StageRun a = run_rig(mask, p.dir / "truth.json", dir / "auto", set);
  const auto& choice = a.metrics["separation_mask"];
  EXPECT_EQ(choice["option"], "auto");
  EXPECT_EQ(choice["chosen"], "solid") << choice.dump();
  EXPECT_GT(choice["wing_bones_named"]["solid"].get<int>(), choice["wing_bones_named"]["thresholded"].get<int>())
      << choice.dump();
  EXPECT_TRUE(named("auto", "l_humerus"));
  set["separation_mask"] = std::string("thresholded");
  const StageRun t = run_rig(mask, p.dir / "truth.json", dir / "thresholded", set);
  EXPECT_EQ(t.metrics["separation_mask"]["chosen"], "thresholded");
  EXPECT_FALSE(t.metrics["separation_mask"]["wing_bones_named"].contains("solid"));
  EXPECT_LT(t.metrics["joints_identifiable"].get<int>(), a.metrics["joints_identifiable"].get<int>());
}

TEST(RigStage, SecondPoseWritesFunctionalEntriesAndTheRig) {
  ivorybill::testing::ScratchDir dir;
  const Poses& p = poses();
  const StageRun r =
      run_rig(rig_test::true_bone_mask(p.tucked), p.dir / "truth.json", dir / "run", p.two_pose_options());
  const auto joints = nlohmann::json::parse(read_file(dir / "run" / "joints.json"));
  const auto& truth = r.metrics["truth"]["joints"];
  for (const std::string name : {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow"}) {
    const auto& j = joints["joints"][name];
    ASSERT_TRUE(j["functional"].is_object()) << name;
    const auto& f = j["functional"];
    // Two poses: one relative rotation, its axis a line; centre null, the line and its sd given.
    EXPECT_EQ(f["determined"], "line") << name << f.dump(1);
    EXPECT_TRUE(f["centre"].is_null()) << name;
    EXPECT_EQ(f["line_direction"].size(), 3u) << name;
    EXPECT_EQ(f["method"], name.find("shoulder") != std::string::npos ? "score" : "sara") << name;
    EXPECT_EQ(j["method"], "combined");
    EXPECT_TRUE(truth[name]["functional"].contains("line_distance_voxels")) << name;
    EXPECT_TRUE(truth[name].contains("combined")) << name;
  }
  EXPECT_EQ(r.metrics["functional_fits"]["poses"], 2);
  int lines = 0;
  for (const auto& [name, j] : joints["joints"].items())
    lines += j["functional"].is_object() && j["functional"]["determined"] == "line";
  EXPECT_EQ(r.metrics["functional_fits"]["joints_with_line"], lines);
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "second_pose_bones.seg.nrrd"));
  // The shoulders and elbows carried into the second scan (the tiny preset's hands are too small to track).
  EXPECT_GE(io::read_slicer_markups(dir / "run" / "second_pose_joints.mrk.json").size(), 4u);

  // rig.json: a root from the torso, parents first, frames and limits.
  ASSERT_TRUE(r.metrics["rig_built"].get<bool>()) << nlohmann::json(r.warnings).dump(1);
  const auto rig = nlohmann::json::parse(read_file(dir / "run" / "rig.json"));
  EXPECT_EQ(rig["schema"], "ivorybill.rig/1");
  EXPECT_EQ(rig["units"], "mm");
  EXPECT_EQ(rig["joints"][0]["name"], "root");
  EXPECT_TRUE(rig["joints"][0]["parent"].is_null());
  EXPECT_EQ(rig["root_source"], "centroid of the sternum piece");
  std::map<std::string, int> seen;
  for (const auto& j : rig["joints"]) {
    if (!j["parent"].is_null()) {
      EXPECT_TRUE(seen.count(j["parent"].get<std::string>())) << j["name"];
    }
    seen[j["name"].get<std::string>()] = 1;
    EXPECT_EQ(j["rest_world"].size(), 16u);
    EXPECT_EQ(j["limits_deg"]["y"].size(), 2u);
  }
  // The wings, and the joints placed by rules: neck, head, tail, legs and feet, and the hands hanging from the
  // wrists where those are identifiable.
  for (const char* name : {"l_shoulder", "l_elbow", "r_shoulder", "r_elbow", "neck_1", "neck_5", "head", "pygostyle",
                           "r_hip", "r_knee", "r_ankle", "r_foot"})
    EXPECT_TRUE(seen.count(name)) << name;
  for (const std::string side : {"l_", "r_"})
    if (joints["joints"][side + "wrist"]["identifiable"].get<bool>()) {
      EXPECT_TRUE(seen.count(side + "carpometacarpus") && seen.count(side + "major_digit")) << side;
    }
  // The shoulder's limit: elevation 90 deg / depression 35 deg (Wang 2007, thesis 2.3.3), possibly widened.
  for (const auto& j : rig["joints"]) {
    if (j["name"] == "r_shoulder") {
      EXPECT_LE(j["limits_deg"]["y"][0].get<double>(), -35.0 + 1e-9);
    }
  }
}

TEST(RigStage, MirrorsTheLeftFromTheRight) {
  ivorybill::testing::ScratchDir dir;
  const Poses& p = poses();
  auto o = p.two_pose_options();
  o["mirror"] = std::string("left_from_right");
  const StageRun r = run_rig(rig_test::true_bone_mask(p.tucked), p.dir / "truth.json", dir / "run", o);
  ASSERT_TRUE(r.metrics["rig_built"].get<bool>());
  const auto rig = nlohmann::json::parse(read_file(dir / "run" / "rig.json"));
  EXPECT_EQ(rig["mirror"], "left_from_right");
  glm::dvec3 l(0.0), rr(0.0);
  for (const auto& j : rig["joints"]) {
    if (j["name"] == "l_elbow") {
      EXPECT_EQ(j["source"], "mirror(r_elbow)");
      l = {j["centre"][0].get<double>(), j["centre"][1].get<double>(), j["centre"][2].get<double>()};
    }
    if (j["name"] == "r_elbow")
      rr = {j["centre"][0].get<double>(), j["centre"][1].get<double>(), j["centre"][2].get<double>()};
  }
  // The phantom's midsagittal plane is x = 0 (LPS): the mirrored left elbow is the right one with x negated.
  EXPECT_NEAR(l.x, -rr.x, 2.0);
  EXPECT_NEAR(l.y, rr.y, 1.0);
  EXPECT_NEAR(l.z, rr.z, 1.0);
}

TEST(RigStage, ABoneMissingInTheSecondPoseLeavesTheGeometricCentre) {
  ivorybill::testing::ScratchDir dir;
  const Poses& p = poses();
  const StageRun r = run_rig(rig_test::true_bone_mask(p.tucked), p.dir / "truth.json", dir / "run",
                             p.two_pose_options("spread_no_l_humerus.nrrd"));
  const auto joints = nlohmann::json::parse(read_file(dir / "run" / "joints.json"));
  for (const char* name : {"l_shoulder", "l_elbow"}) {
    const auto& j = joints["joints"][name];
    const std::string reason = j["functional"]["reason"].get<std::string>();
    EXPECT_NE(reason.find(name), std::string::npos) << reason;
    EXPECT_NE(reason.find("l_humerus"), std::string::npos) << reason;
    EXPECT_NE(reason.find("second pose"), std::string::npos) << reason;
    EXPECT_EQ(j["functional"]["determined"], "nothing");
    // The geometric estimate stands.
    EXPECT_EQ(j["centre"], j["geometric"]["centre"]) << name;
  }
  // The right side is unaffected.
  EXPECT_EQ(joints["joints"]["r_shoulder"]["functional"]["determined"], "line");
}

TEST(RigStage, AMissingSecondPoseFileIsAnInputError) {
  ivorybill::testing::ScratchDir dir;
  const Poses& p = poses();
  try {
    run_rig(rig_test::true_bone_mask(p.tucked), p.dir / "truth.json", dir / "run",
            {{"second_pose", (dir / "absent.nrrd").string()}});
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("rig.second_pose"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("absent.nrrd"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ivorybill::pipeline
