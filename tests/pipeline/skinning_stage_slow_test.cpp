// The skinning stage on the bundled sample (its skin surface, the wingbeat of its true rig): the files it writes
// read back (the weights as a paintable .vtp whose weights sum to 1, the per-frame skins, the glTF checked by the
// Khronos validator when it is installed), its measures and times, painted weights given back, and bad painted
// weights named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/mesh_writer.h"
#include "io/pvd_collection.h"
#include "pipeline/pipeline_config.h"
#include "pipeline/runner.h"
#include "pipeline/stage_cache.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class SkinningStage : public ::testing::Test {
 protected:
  void SetUp() override {
    const fs::path src = ivorybill::testing::source_dir();
    write_file_atomic(dir_ / "p.yaml",
                      fmt::format("pipeline: skinning_test\ninput: {}\nstages:\n  load: {{}}\n  thresholds: {{}}\n"
                                  "  skin_mask: {{}}\n  skin_surface:\n    decimate_reduction: 0.75\n"
                                  "  wingbeat:\n    rig_file: {}\n    curves: {}\n    frames: 24\n    pictures: false\n"
                                  "  skinning:\n    pictures: false\n",
                                  (src / "data_samples/phantom_sample/tucked/ct.nrrd").string(),
                                  (src / "data_samples/phantom_sample/tucked/truth_rig.json").string(),
                                  (src / "data_samples/kinematics/dial1991_starling.yaml").string()));
  }
  RunOutcome run(const std::vector<std::string>& sets, const std::string& out) {
    ConfigOverrides o;
    o.sets = sets;
    RunOptions r;
    r.out = dir_ / out;
    r.force = true;
    r.command_line = "test";
    r.cache = &cache_;  // the stages before skinning are computed once
    return run_pipeline(load_pipeline(dir_ / "p.yaml", o), r);
  }
  std::string error_of(const std::vector<std::string>& sets) {
    try {
      run(sets, "bad");
    } catch (const std::exception& e) {
      return e.what();
    }
    return "no error";
  }
  static nlohmann::json metrics(const RunOutcome& r) {
    return nlohmann::json::parse(read_file(r.run_dir / "metrics.json"))["skinning"];
  }
  ivorybill::testing::ScratchDir dir_;
  StageCache cache_{dir_ / "cache", 0};
};

// The bundled wingbeat pipeline, whose rig stage gives the bone meshes: the trunk's bone surfaces as heat
// sources keep the body's skin with the body, and the skin's volume gain at the top of the stroke falls (on the
// tucked sample at 120 frames when written: a peak of 141 % of rest with the trunk's axis alone, 129 % with its
// surfaces).
TEST(SkinningStageTrunk, TrunkSurfacesLowerTheSkinsVolumeGain) {
  ivorybill::testing::ScratchDir dir;
  StageCache cache{dir / "cache", 0};
  auto peak = [&](const std::string& trunk, nlohmann::json* weights) {
    ConfigOverrides o;
    o.sets = {"wingbeat.frames=48",  "wingbeat.pictures=false", "skinning.pictures=false",
              "skinning.gltf=false", "rig.picture=false",       "skinning.trunk_surfaces=" + trunk};
    RunOptions r;
    r.out = dir / ("run_" + trunk);
    r.force = true;
    r.command_line = "test";
    r.cache = &cache;
    const RunOutcome out =
        run_pipeline(load_pipeline(ivorybill::testing::source_dir() / "pipelines/wingbeat.yaml", o), r);
    const nlohmann::json m = nlohmann::json::parse(read_file(out.run_dir / "metrics.json"))["skinning"];
    if (weights) *weights = m["weights"];
    return m["measures"]["volume"]["max_percent_of_rest"].get<double>();
  };
  nlohmann::json with_weights, without_weights;
  const double with_surfaces = peak("true", &with_weights), axis_only = peak("false", &without_weights);
  EXPECT_GT(with_weights["bone_heat"]["trunk_surface_points"].get<int>(), 100);
  EXPECT_EQ(without_weights["bone_heat"]["trunk_surface_points"].get<int>(), 0);
  EXPECT_LT(with_surfaces, axis_only - 5.0) << "volume peak, % of rest";
  EXPECT_LT(with_surfaces, 135.0);
}

TEST_F(SkinningStage, WeightsFramesAndGltfOfTheSample) {
  const RunOutcome r = run({}, "run");
  const nlohmann::json m = metrics(r);
  const fs::path out = r.run_dir / "wingbeat";
  // The weights: one array per joint, summing to 1 at every vertex, none negative.
  io::VertexArrays arrays;
  const TriMesh skin = io::read_vtp_with_arrays(out / "skin_weights.vtp", arrays);
  ASSERT_GE(arrays.size(), 20u);
  EXPECT_EQ(m["weights"]["joints"].get<std::size_t>(), arrays.size());
  for (std::size_t v = 0; v < skin.vertices.size(); v += 97) {
    double sum = 0.0;
    for (const auto& [joint, w] : arrays) {
      EXPECT_GE(w[v], 0.0f) << joint;
      sum += w[v];
    }
    EXPECT_NEAR(sum, 1.0, 1e-5) << "vertex " << v;
  }
  // Every frame's skin, as a ParaView series.
  EXPECT_EQ(io::read_pvd(out / "skin.pvd").size(), 24u);
  const TriMesh f5 = io::read_mesh(out / "skin/skin_0005.vtp");
  EXPECT_EQ(f5.vertices.size(), skin.vertices.size());
  // The glTF: a binary glTF 2.0 of the stated size.
  const std::string glb = read_file(out / "specimen.glb");
  ASSERT_GE(glb.size(), 12u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_EQ(m["gltf"]["bytes"].get<std::size_t>(), glb.size());
  // Times: weights and 24 frames of skinning well within the budgets (10 s, 2 s for 50 k x 120).
  EXPECT_LT(m["weights"]["seconds"].get<double>(), 10.0);
  EXPECT_LT(m["skinning_seconds"].get<double>(), 2.0);
  // The measures are there and finite (their values are the benchmark's business).
  EXPECT_GT(m["measures"]["rest_volume_mm3"].get<double>(), 1e5);
  EXPECT_TRUE(m["measures"]["cross_sections"].contains("l_elbow"));

  // The Khronos validator, when installed (scripts/install_deps.sh).
  const char* env = std::getenv("IVORYBILL_NODE_TOOLS");
  const fs::path tools = env && *env ? fs::path(env) : fs::path("/opt/ivorybill/node_tools");
  if (ivorybill::testing::run_command("command -v node").exit_code == 0 &&
      fs::exists(tools / "node_modules/gltf-validator/package.json")) {
    const fs::path script = ivorybill::testing::source_dir() / "tests/motion/gltf_validate.cjs";
    const auto v = ivorybill::testing::run_command("timeout 300 node " + script.string() + " " + tools.string() + " " +
                                                   (out / "specimen.glb").string() + " 2>&1");
    ASSERT_EQ(v.exit_code, 0) << v.output;
    const nlohmann::json report = nlohmann::json::parse(v.output);
    EXPECT_EQ(report["numErrors"], 0) << v.output;
    EXPECT_EQ(report["info"]["hasSkins"], true);
    EXPECT_LE(report["info"]["maxInfluences"].get<int>(), 4);
  }

  // Painted weights given back: the same weights give the same skin.
  const RunOutcome painted =
      run({"skinning.weights=file", "skinning.weights_file=" + (out / "skin_weights.vtp").string()}, "painted");
  const TriMesh p5 = io::read_mesh(painted.run_dir / "wingbeat/skin/skin_0005.vtp");
  double worst = 0.0;
  for (std::size_t v = 0; v < f5.vertices.size(); ++v)
    worst = std::max(worst, glm::length(p5.vertices[v] - f5.vertices[v]));
  EXPECT_LT(worst, 1e-3);  // float weights in the file

  // Bad painted weights: a negative one names the joint and vertex; another mesh names the counts.
  arrays[0].second[3] = -0.5f;
  io::write_vtp_with_arrays(dir_ / "negative.vtp", skin, arrays);
  const std::string negative =
      error_of({"skinning.weights=file", "skinning.weights_file=" + (dir_ / "negative.vtp").string()});
  EXPECT_THAT(negative, HasSubstr(arrays[0].first));
  EXPECT_THAT(negative, HasSubstr("negative.vtp"));
  TriMesh small;
  small.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  small.triangles = {{0, 1, 2}};
  io::write_vtp_with_arrays(dir_ / "small.vtp", small, {{"root", {1.0f, 1.0f, 1.0f}}});
  EXPECT_THAT(error_of({"skinning.weights=file", "skinning.weights_file=" + (dir_ / "small.vtp").string()}),
              HasSubstr("3 vertices"));
  EXPECT_THAT(error_of({"skinning.weights=file"}), HasSubstr("weights_file is empty"));
}

}  // namespace
}  // namespace ivorybill::pipeline
