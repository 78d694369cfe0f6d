// The patagium and patagium_fem stages on the bundled sample with its true rig: both wings' folds found, meshed and
// written (the VTU read back, the Gmsh file checked by gmsh when it is installed); with the spread pose's true joint
// centres and its scan as the second pose, the right wing solved into it and compared with the spread scan's fold;
// patagium_fem without a second pose, and a second pose that lacks a joint, named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "io/nrrd_writer.h"
#include "io/pvd_collection.h"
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
    const std::string stages = fmt::format(
        "pipeline: patagium_test\ninput: {}\nstages:\n  load: {{}}\n  thresholds: {{}}\n  skin_mask: {{}}\n"
        "  bone_mask: {{}}\n  patagium:\n    rig_file: {}\n",
        (src / "data_samples/phantom_sample/tucked/ct.nrrd").string(),
        (src / "data_samples/phantom_sample/tucked/truth_rig.json").string());
    write_file_atomic(dir_ / "p.yaml", stages);
    write_file_atomic(dir_ / "p_fem.yaml", stages + "  patagium_fem: {}\n");
    // The wingbeat before the patagium: its pose at a phase loads the model.
    const std::string wingbeat =
        fmt::format("  wingbeat:\n    rig_file: {}\n    curves: {}\n    frames: 40\n    pictures: false\n",
                    (src / "data_samples/phantom_sample/tucked/truth_rig.json").string(),
                    (src / "data_samples/kinematics/dial1991_starling.yaml").string());
    const std::size_t at = stages.find("  patagium:");
    write_file_atomic(dir_ / "p_wingbeat.yaml",
                      stages.substr(0, at) + wingbeat + stages.substr(at) + "  patagium_fem: {}\n");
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
  RunOutcome run(const std::vector<std::string>& sets, const std::string& out, const std::string& pipeline = "p.yaml") {
    ConfigOverrides o;
    o.sets = sets;
    RunOptions r;
    r.out = dir_ / out;
    r.force = true;
    r.command_line = "test";
    r.cache = &cache_;
    return run_pipeline(load_pipeline(dir_ / pipeline, o), r);
  }
  static nlohmann::json metrics(const RunOutcome& r, const std::string& stage = "patagium") {
    return nlohmann::json::parse(read_file(r.run_dir / "metrics.json"))[stage];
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
  EXPECT_TRUE(fs::exists(r.run_dir / "report/patagium_l_mesh_quality.png"));
}

TEST_F(PatagiumStage, RightWingSolvedIntoTheSpreadPoseAndComparedWithItsScan) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  po.pose = phantom::Pose::spread;
  io::write_nrrd(dir_ / "spread.nrrd", phantom::make_phantom(po).ct);
  const RunOutcome r =
      run({"patagium.sides=right", "patagium.second_pose_joints=" + (dir_ / "spread_joints.mrk.json").string(),
           "patagium.second_pose_scan=" + (dir_ / "spread.nrrd").string()},
          "two_poses", "p_fem.yaml");
  const nlohmann::json fold = metrics(r)["r"]["second_pose_fold"];
  EXPECT_GT(fold["voxels"].get<std::int64_t>(), 1000) << fold.dump();
  const nlohmann::json m = metrics(r, "patagium_fem")["r"];
  std::printf("[ patagium stage ] right wing solved: %s\n", m.dump().c_str());
  EXPECT_GT(m["max_principal_stretch"].get<double>(), 1.1);
  EXPECT_GT(m["min_volume_ratio"].get<double>(), 0.0);
  // The ligament lengthens with the shoulder-wrist chord (see tests/fem/patagium_fem_slow_test.cpp).
  EXPECT_NEAR(m["chord_lengthening_points_of_rig"].get<double>(), 0.0, 5.0);
  // The solved membrane lies nearer the spread scan's fold than the rigidly carried one.
  const nlohmann::json d = m["to_second_scan_fold"];
  EXPECT_LT(d["solved"]["mean_mm"].get<double>(), d["rigidly_carried"]["mean_mm"].get<double>()) << d.dump();
  EXPECT_LT(d["solved"]["mean_mm"].get<double>(), 2.5) << d.dump();
  // The outputs: the last step with its fields, every step as a ParaView series, the pictures.
  const io::TetGrid solved = io::read_vtu(r.run_dir / "patagium/r_solved.vtu");
  ASSERT_EQ(solved.point_arrays.size(), 3u);
  EXPECT_EQ(solved.point_arrays[0].name, "displacement_mm");
  ASSERT_EQ(solved.cell_value_arrays.size(), 3u);
  EXPECT_EQ(solved.cell_value_arrays[0].name, "max_principal_stretch");
  EXPECT_NEAR(*std::max_element(solved.cell_value_arrays[0].values.begin(), solved.cell_value_arrays[0].values.end()),
              m["max_principal_stretch"].get<double>(), 1e-12);
  const std::vector<io::PvdEntry> steps = io::read_pvd(r.run_dir / "patagium/r_steps.pvd");
  EXPECT_EQ(steps.size(), m["steps"].size());
  EXPECT_FALSE(fs::exists(r.run_dir / "patagium/l_solved.vtu"));
  for (const std::string picture : {"patagium_r_mesh_quality.png", "patagium_r_chord.png"})
    EXPECT_TRUE(fs::exists(r.run_dir / "report" / picture)) << picture;
}

// Mid-downstroke of the starling's cycle (Dial, Goslow & Jenkins 1991): the wing spread from the scan's tucked pose.
TEST_F(PatagiumStage, RightWingSolvedIntoAWingbeatPhase) {
  const RunOutcome r = run({"patagium.sides=right", "patagium.wingbeat_phase=0.25"}, "wingbeat", "p_wingbeat.yaml");
  EXPECT_THAT(metrics(r)["second_pose"].get<std::string>(), HasSubstr("the wingbeat at phase 0.25 (frame 10 of 40)"));
  const nlohmann::json m = metrics(r, "patagium_fem")["r"];
  std::printf("[ patagium stage ] right wing solved into the wingbeat at phase 0.25: %s\n", m.dump().c_str());
  EXPECT_GT(m["steps"].size(), 1u);  // a large motion, in steps along the bones' arcs
  EXPECT_GT(m["shoulder_wrist_mm"]["second_pose"].get<double>(), m["shoulder_wrist_mm"]["first_pose"].get<double>());
  EXPECT_GT(m["min_volume_ratio"].get<double>(), 0.0);
  EXPECT_NEAR(m["chord_lengthening_points_of_rig"].get<double>(), 0.0, 10.0);
  EXPECT_FALSE(m.contains("to_second_scan_fold"));  // no scan of that pose
  // Without the wingbeat stage, the phase is refused with what to do.
  try {
    run({"patagium.wingbeat_phase=0.25"}, "no_wingbeat", "p_fem.yaml");
    FAIL() << "a wingbeat phase without a wingbeat was accepted";
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr("run the wingbeat stage before patagium"));
  }
}

TEST_F(PatagiumStage, NothingToSolveWithoutASecondPoseIsSaidNotFailed) {
  const RunOutcome r = run({"patagium.sides=right"}, "no_second", "p_fem.yaml");
  EXPECT_EQ(metrics(r, "patagium_fem")["solved_wings"].get<int>(), 0);
  const nlohmann::json manifest = nlohmann::json::parse(read_file(r.run_dir / "manifest.json"));
  EXPECT_THAT(manifest["warnings"].dump(), HasSubstr("nothing solved: no wing's model has a load"));
  EXPECT_TRUE(fs::exists(r.run_dir / "patagium/r.inp"));
  EXPECT_FALSE(fs::exists(r.run_dir / "patagium/r_solved.vtu"));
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
