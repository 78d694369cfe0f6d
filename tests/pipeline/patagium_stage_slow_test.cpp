// The patagium stage on the bundled sample with its true rig: both wings' folds found, meshed and written (the
// VTU read back, the Gmsh file checked by gmsh when it is installed); with the spread pose's true joint centres as
// the second pose, the right wing solved into it; and a second pose that lacks a joint named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "io/slicer_markups.h"
#include "io/vtu_writer.h"
#include "phantom/phantom.h"
#include "pipeline/pipeline_config.h"
#include "pipeline/runner.h"
#include "pipeline/stage_cache.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class PatagiumStage : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path src = ivorybill::testing::source_dir();
    write_file_atomic(dir_ / "p.yaml",
                      fmt::format("pipeline: patagium_test\ninput: {}\nstages:\n  load: {{}}\n  thresholds: {{}}\n"
                                  "  skin_mask: {{}}\n  bone_mask: {{}}\n  patagium:\n    rig_file: {}\n",
                                  (src / "data_samples/phantom_sample/tucked/ct.nrrd").string(),
                                  (src / "data_samples/phantom_sample/tucked/truth_rig.json").string()));
    // The spread pose's true joint centres (every preset scans the same specimen: the tiny one is quickest).
    phantom::PhantomOptions po;
    po.preset = phantom::Preset::tiny;
    po.pose = phantom::Pose::spread;
    const phantom::SpecimenTruth spread = phantom::SpecimenTruth::from_json(phantom::make_phantom(po).truth);
    std::vector<io::MarkupPoint> joints, partial;
    for (const std::string side : {"l", "r"})
      for (const std::string joint : {"shoulder", "elbow", "wrist", "digit"}) {
        const std::string label = side + "_" + (joint == "digit" ? "major_digit" : joint);
        joints.push_back({label, spread.joint_centre(side + "_" + joint)});
        if (joint != "elbow") partial.push_back(joints.back());
      }
    io::write_mrk_json(dir_ / "spread_joints.mrk.json", joints, "spread");
    io::write_mrk_json(dir_ / "no_elbow.mrk.json", partial, "spread");
  }
  RunOutcome run(const std::vector<std::string>& sets, const std::string& out) {
    ConfigOverrides o;
    o.sets = sets;
    RunOptions r;
    r.out = dir_ / out;
    r.force = true;
    r.command_line = "test";
    r.cache = &cache_;
    return run_pipeline(load_pipeline(dir_ / "p.yaml", o), r);
  }
  static nlohmann::json metrics(const RunOutcome& r) {
    return nlohmann::json::parse(read_file(r.run_dir / "metrics.json"))["patagium"];
  }
  ivorybill::testing::ScratchDir dir_;
  StageCache cache_{dir_ / "cache", 0};
};

TEST_F(PatagiumStage, BothWingsModelledAndWrittenFromOnePose) {
  const RunOutcome r = run({}, "one_pose");
  const nlohmann::json m = metrics(r);
  for (const std::string side : {"l", "r"}) {
    ASSERT_FALSE(m[side].contains("error")) << m[side].dump();
    const double thickness = m[side]["thickness_mm"].get<double>();
    const auto tets = m[side]["mesh"]["tetrahedra"].get<std::int64_t>();
    std::printf(
        "[ patagium stage ] %s wing: %lld voxels, thickness %.2f mm, mid-surface %.0f mm^2, %lld tets, worst "
        "radius-edge %.2f (%lld above 2), worst dihedral %.1f deg; model %s\n",
        side.c_str(), static_cast<long long>(m[side]["voxels"]["voxels"].get<std::int64_t>()), thickness,
        m[side]["mid_surface_area_mm2"].get<double>(), static_cast<long long>(tets),
        m[side]["mesh"]["worst_radius_edge"].get<double>(),
        static_cast<long long>(m[side]["mesh"]["above_radius_edge_bound"].get<std::int64_t>()),
        m[side]["mesh"]["worst_min_dihedral_deg"].get<double>(), m[side]["model"].dump().c_str());
    EXPECT_NEAR(thickness, 1.2, 0.2);  // the phantom's fold is 1.2 mm
    EXPECT_GT(tets, 10000);
    const io::TetGrid grid = io::read_vtu(r.run_dir / ("patagium/" + side + "_mesh.vtu"));
    EXPECT_EQ(static_cast<std::int64_t>(grid.tets.size()), tets);
    for (const std::string ext : {".inp", ".msh", ".feb"})
      EXPECT_TRUE(fs::exists(r.run_dir / ("patagium/" + side + ext))) << side << ext;
    if (ivorybill::testing::run_command("command -v gmsh").exit_code == 0) {
      const auto check = ivorybill::testing::run_command(
          "gmsh '" + (r.run_dir / ("patagium/" + side + ".msh")).string() + "' -check 2>&1");
      EXPECT_EQ(check.exit_code, 0) << check.output;
      EXPECT_THAT(check.output, ::testing::Not(HasSubstr("Error")));
    }
  }
  EXPECT_FALSE(fs::exists(r.run_dir / "patagium/r_solved.vtu"));  // no second pose, nothing solved
}

TEST_F(PatagiumStage, RightWingSolvedIntoTheSpreadPose) {
  const RunOutcome r =
      run({"patagium.sides=right", "patagium.second_pose_joints=" + (dir_ / "spread_joints.mrk.json").string()},
          "two_poses");
  const nlohmann::json m = metrics(r)["r"];
  ASSERT_TRUE(m.contains("solve")) << m.dump();
  std::printf("[ patagium stage ] right wing solved: %s\n", m["solve"].dump().c_str());
  EXPECT_GT(m["solve"]["max_principal_stretch"].get<double>(), 1.1);
  // The ligament lengthens with the shoulder-wrist chord (see tests/fem/patagium_fem_slow_test.cpp).
  const double chord = m["solve"]["ligament_chord_mm"]["second_pose"].get<double>() -
                       m["solve"]["ligament_chord_mm"]["first_pose"].get<double>();
  const double rig = m["solve"]["shoulder_wrist_mm"]["second_pose"].get<double>() -
                     m["solve"]["shoulder_wrist_mm"]["first_pose"].get<double>();
  EXPECT_NEAR(chord, rig, 0.05 * m["solve"]["shoulder_wrist_mm"]["first_pose"].get<double>());
  const io::TetGrid solved = io::read_vtu(r.run_dir / "patagium/r_solved.vtu");
  ASSERT_EQ(solved.point_arrays.size(), 3u);
  EXPECT_EQ(solved.point_arrays[0].name, "displacement_mm");
  EXPECT_FALSE(fs::exists(r.run_dir / "patagium/l_solved.vtu"));
}

TEST_F(PatagiumStage, SecondPoseWithoutAnElbowIsNamed) {
  try {
    run({"patagium.second_pose_joints=" + (dir_ / "no_elbow.mrk.json").string()}, "bad");
    FAIL() << "a second pose without elbows was accepted";
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr("no point labelled l_elbow"));
  }
}

}  // namespace
}  // namespace ivorybill::pipeline
