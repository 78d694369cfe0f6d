#include "pipeline/stage_cache.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/plane.h"
#include "core/tri_mesh.h"
#include "io/nrrd_writer.h"
#include "motion/motion_cycle.h"
#include "pipeline/artifact_codec.h"
#include "pipeline/runner.h"
#include "pipeline/stages/bone_outputs.h"
#include "pipeline/stages/patagium_models.h"
#include "pipeline/stages/rig_input.h"
#include "pipeline/stages/stages.h"
#include "rig/rig_model.h"
#include "support/ball_scan.h"
#include "support/test_support.h"
#include "volume/hu_statistics.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;

template <class T>
std::any held(T v) {
  return std::make_shared<const T>(std::move(v));
}
template <class T>
const T& value(const std::any& a) {
  return **std::any_cast<std::shared_ptr<const T>>(&a);
}
template <class T>
T round_trip(const T& v) {
  const std::any a = held(v);
  const ArtifactCodec* c = codec_for(a);
  EXPECT_NE(c, nullptr);
  const std::string bytes = c->encode(a);
  return value<T>(codec_named(c->type)->decode(bytes, "test"));
}

TEST(ArtifactCodec, EveryArtifactTypeComesBackBitIdentical) {
  Volume v;
  v.geometry.dims = {3, 2, 2};
  v.geometry.spacing = {0.5, 0.7, 1.3};
  v.geometry.origin = {-1.25, 2.5, 3};
  v.geometry.direction = glm::dmat3(0, 1, 0, -1, 0, 0, 0, 0, 1);
  v.voxels = {-1024, 0, 40, 3071, 7, -7, 1, 2, 3, 4, 5, 6};
  const Volume v2 = round_trip(v);
  EXPECT_TRUE(v2.geometry.same_grid(v.geometry));
  EXPECT_EQ(v2.voxels, v.voxels);

  LabelMap m;
  m.geometry = v.geometry;
  m.voxels = {0, 1, 1, 0, 255, 0, 1, 0, 0, 1, 1, 1};
  EXPECT_EQ(round_trip(m).voxels, m.voxels);

  TriMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.1234567890123}};
  t.triangles = {{0, 1, 2}};
  const TriMesh t2 = round_trip(t);
  EXPECT_EQ(t2.vertices, t.vertices);
  EXPECT_EQ(t2.triangles, t.triangles);

  const Plane p2 = round_trip(Plane{{0, 0.6, 0.8}, {1, 2, 3}});
  EXPECT_EQ(p2.normal, glm::dvec3(0, 0.6, 0.8));
  EXPECT_EQ(p2.point, glm::dvec3(1, 2, 3));

  const stages::Thresholds th2 = round_trip(stages::Thresholds{-400.5, 300, 40, 1000});
  EXPECT_EQ(th2.air_tissue_hu, -400.5);
  EXPECT_EQ(th2.window_width_hu, 1000);

  volume::HuStatistics s;
  s.voxel_count = 12;
  s.voxel_volume_mm3 = 0.455;
  s.min_hu = -1024;
  s.max_hu = 3071;
  s.mean_hu = 12.25;
  s.std_hu = 800.5;
  s.percentiles = {{1, -1000}, {50, 0}, {99, 2000}};
  s.band_fractions = {{"air", 0.25}, {"bone", 0.75}};
  s.histogram_first_hu = -1030;
  s.bin_width_hu = 10;
  s.histogram = {1, 0, 5, 6};
  const volume::HuStatistics s2 = round_trip(s);
  EXPECT_EQ(s2.to_json(true), s.to_json(true));

  // The rig, its bone meshes and the wingbeat's cycle (the rig, wingbeat and skinning stages hand them on).
  const rig::SpecimenAxes axes{{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
  std::map<std::string, glm::dvec3> centres{{"root", {0, 0, 0}}, {"sacrum", {0, 2, -30}}, {"tail_base", {0, 3, -60}}};
  rig::RigBuildOptions build;
  build.omit_missing = true;
  const rig::Rig rig = rig::build_rig(centres, axes, build);
  const rig::Rig rig2 = round_trip(rig);
  ASSERT_EQ(rig2.joints.size(), rig.joints.size());
  for (std::size_t j = 0; j < rig.joints.size(); ++j) EXPECT_EQ(rig2.joints[j], rig.joints[j]);
  stages::NamedBoneMesh bone{7, "l_humerus", {0.1, 0.2, 0.3}, t};
  const auto bones = round_trip(std::vector<stages::NamedBoneMesh>{bone});
  ASSERT_EQ(bones.size(), 1u);
  EXPECT_EQ(bones[0].name, "l_humerus");
  EXPECT_EQ(bones[0].label, 7);
  EXPECT_EQ(bones[0].mesh.vertices, t.vertices);
  motion::MotionCycle cycle = motion::rest_cycle(rig, 3, 0.2);
  cycle.world[1][1][3] = glm::dvec4(1.0, 2.0, 3.0, 1.0);
  const motion::MotionCycle c2 = round_trip(cycle);
  ASSERT_EQ(c2.frame_count(), 3u);
  EXPECT_NEAR(glm::length(c2.position(1, 1) - glm::dvec3(1.0, 2.0, 3.0)), 0.0, 1e-12);
  EXPECT_EQ(c2.period_s, 0.2);

  // The second pose and the patagium's models (the rig stage hands them to patagium, patagium to patagium_fem).
  const stages::SecondPose pose2 = round_trip(stages::SecondPose{"spread/ct.nrrd", {{"r_elbow", {1.5, -2, 1e-9}}}});
  EXPECT_EQ(pose2.scan, "spread/ct.nrrd");
  EXPECT_EQ(pose2.joint_centres.at("r_elbow"), glm::dvec3(1.5, -2, 1e-9));
  stages::WingPatagium wing;
  wing.side = "r";
  fem::FemModel& fm = wing.model.model;
  fm.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1.0 / 3.0}};
  fm.tets = {{0, 1, 2, 3}};
  fm.materials = {{"SKIN", 0.1, 0.2, "[E] test"}};
  fm.element_sets = {{"SKIN", {0}, "SKIN"}};
  fm.node_sets = {{"HUMERUS", {0, 1, 2}}};
  fm.steps = {{"pose_1", {{"HUMERUS", {{0, 0, 0.1}, {0, 0, 0.2}, {0, 0, 0.3}}}}}};
  fm.prescribed_components = {{"HUMERUS", {true, false, true}}};
  wing.model.attached = {"HUMERUS"};
  wing.model.chord_start = 1, wing.model.chord_end = 2;
  wing.model.max_rotation_deg = 12.5;
  wing.rest = {{1, 2, 3}, {4, 5, 6}, {7, 8, 9}, {10, 11, 12}};
  wing.moved = fem::WingJointCentres{{1, 2, 3}, {4, 5, 7}, {7, 8, 10}, {10, 11, 13}};
  wing.second_pose_fold_mm = {{0.5, 0.25, 0.125}};
  wing.axes = {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}};
  const stages::PatagiumModels wings = round_trip(stages::PatagiumModels{wing, stages::WingPatagium{}});
  ASSERT_EQ(wings.size(), 2u);
  const stages::WingPatagium& w2 = wings[0];
  EXPECT_EQ(w2.side, "r");
  EXPECT_EQ(w2.model.model.nodes, fm.nodes);
  EXPECT_EQ(w2.model.model.tets, fm.tets);
  EXPECT_EQ(w2.model.model.materials[0].source, "[E] test");
  EXPECT_EQ(w2.model.model.element_sets[0].elements, fm.element_sets[0].elements);
  EXPECT_EQ(w2.model.model.node_sets[0].nodes, fm.node_sets[0].nodes);
  EXPECT_EQ(w2.model.model.steps[0].displacement_mm.at("HUMERUS"), fm.steps[0].displacement_mm.at("HUMERUS"));
  EXPECT_EQ(w2.model.model.components_of("HUMERUS"), (std::array<bool, 3>{true, false, true}));
  EXPECT_EQ(w2.model.attached, wing.model.attached);
  EXPECT_EQ(w2.model.chord_end, 2);
  EXPECT_EQ(w2.model.max_rotation_deg, 12.5);
  ASSERT_TRUE(w2.moved.has_value());
  EXPECT_EQ(w2.moved->wrist, glm::dvec3(7, 8, 10));
  EXPECT_EQ(w2.second_pose_fold_mm, wing.second_pose_fold_mm);
  EXPECT_EQ(w2.axes.anterior, glm::dvec3(0, 0, -1));
  EXPECT_FALSE(wings[1].moved.has_value());
}

TEST(ArtifactCodec, DamagedBytesAreAnErrorNotAValue) {
  TriMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.triangles = {{0, 1, 2}};
  const std::any a = held(t);
  const ArtifactCodec* c = codec_for(a);
  std::string bytes = c->encode(a);
  EXPECT_THROW(c->decode(bytes.substr(0, bytes.size() - 5), "f.bin"), InvalidInputError);
  EXPECT_THROW(c->decode(bytes + "x", "f.bin"), InvalidInputError);
  EXPECT_THROW(codec_named("label_map")->decode(bytes, "f.bin"), InvalidInputError);
  std::string bad_index = bytes;
  bad_index[bad_index.size() - 1] = 0x7f;  // the last triangle index, now far past the vertices
  EXPECT_THROW(c->decode(bad_index, "f.bin"), InvalidInputError);
  EXPECT_EQ(codec_for(std::any(std::make_shared<const int>(3))), nullptr);
}

TEST(StageCache, ManyStoresStayWithinTheBoundNewestKept) {
  ivorybill::testing::ScratchDir dir;
  StageCache cache(dir / "cache", 50'000);
  LabelMap m;
  m.geometry.dims = {10, 10, 100};
  m.voxels.assign(10'000, 1);  // a 10 kB artifact per entry
  for (int i = 0; i < 20; ++i) {
    const std::string key = fmt::format("{:064d}", i);
    auto lock = cache.lock(key);
    StageResult r;
    r.artifacts.emplace_back("mask", std::make_shared<const LabelMap>(m));
    ASSERT_EQ(cache.store(key, "test", r), "");
    std::filesystem::last_write_time(
        dir / "cache/entries" / key / "entry.json",
        std::filesystem::file_time_type::clock::now() - std::chrono::seconds(100 - i));  // stored in order
  }
  EXPECT_LE(cache.size_bytes(), 50'000u);
  EXPECT_GE(cache.size_bytes(), 30'000u);
  EXPECT_TRUE(cache.find(fmt::format("{:064d}", 19)).result.has_value());
  EXPECT_FALSE(cache.find(fmt::format("{:064d}", 0)).result.has_value());
  EXPECT_FALSE(std::filesystem::exists(dir / "cache/locks" / (fmt::format("{:064d}", 0) + ".lock")));
}

// A ball of soft tissue round a ball of bone: every reconstruction stage has real work to do.
class CachedRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::write_ball_scan(dir_ / "scan.nrrd");
    testing::write_text(dir_ / "p.yaml", testing::ball_pipeline("{}", false));
  }
  RunOutcome run(const std::string& out, const std::vector<std::string>& sets, const StageCache* cache) {
    ConfigOverrides o;
    o.sets = sets;
    RunOptions r;
    r.out = dir_ / out;
    r.command_line = "test";
    r.cache = cache;
    return run_pipeline(load_pipeline(dir_ / "p.yaml", o), r);
  }
  static std::map<std::string, std::string> cache_status(const RunOutcome& r) {
    std::map<std::string, std::string> out;
    for (const auto& s : r.manifest["stages"]) out[s["name"]] = s.value("cache", "");
    return out;
  }
  static std::string output_sha(const RunOutcome& r, const std::string& path) {
    for (const auto& o : r.manifest["outputs"])
      if (o["path"] == path) return o["sha256"];
    return "";
  }
  ivorybill::testing::ScratchDir dir_;
};

TEST_F(CachedRunTest, ASecondRunReusesOnlyTheStagesItShares) {
  StageCache cache(dir_ / "cache", 0);
  const RunOutcome a = run("a", {"skin_surface.smoothing_iterations=20"}, &cache);
  for (const auto& [stage, status] : cache_status(a))
    EXPECT_EQ(status, stage == "load" ? "not cacheable" : "computed") << stage;

  const RunOutcome b = run("b", {"skin_surface.smoothing_iterations=5"}, &cache);
  const auto status = cache_status(b);
  EXPECT_EQ(status.at("load"), "not cacheable");  // reading the scan again is as quick
  for (const char* shared : {"hu_statistics", "thresholds", "skin_mask", "bone_mask", "skeleton_surface"})
    EXPECT_EQ(status.at(shared), "hit") << shared;
  EXPECT_EQ(status.at("skin_surface"), "computed");

  // What a hit leaves is what computing leaves: same files, same metrics.
  EXPECT_EQ(output_sha(a, "skeleton.vtp"), output_sha(b, "skeleton.vtp"));
  EXPECT_NE(output_sha(a, "skin.vtp"), output_sha(b, "skin.vtp"));
  const auto ma = nlohmann::json::parse(read_file(a.run_dir / "metrics.json"));
  const auto mb = nlohmann::json::parse(read_file(b.run_dir / "metrics.json"));
  EXPECT_EQ(ma["skeleton_surface"], mb["skeleton_surface"]);
  EXPECT_EQ(ma["bone_mask"], mb["bone_mask"]);
  EXPECT_NE(ma["skin_surface"], mb["skin_surface"]);

  const RunOutcome plain = run("plain", {"skin_surface.smoothing_iterations=5"}, nullptr);
  EXPECT_EQ(output_sha(plain, "skin.vtp"), output_sha(b, "skin.vtp"));
  EXPECT_EQ(output_sha(plain, "skeleton.vtp"), output_sha(b, "skeleton.vtp"));
  EXPECT_EQ(cache_status(plain).at("load"), "off");
}

TEST_F(CachedRunTest, ADamagedEntryIsRecomputedNeverUsed) {
  StageCache cache(dir_ / "cache", 0);
  const RunOutcome a = run("a", {}, &cache);
  // Flip one byte of every cached mesh artifact.
  int damaged = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir_ / "cache" / "entries")) {
    if (e.path().filename() != "skeleton_mesh.bin") continue;
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-3, std::ios::end);
    f.put('\x5a');
    ++damaged;
  }
  ASSERT_EQ(damaged, 1);
  const RunOutcome b = run("b", {}, &cache);
  EXPECT_EQ(cache_status(b).at("skeleton_surface"), "computed");
  EXPECT_EQ(cache_status(b).at("skin_surface"), "hit");
  EXPECT_EQ(output_sha(a, "skeleton.vtp"), output_sha(b, "skeleton.vtp"));
  bool warned = false;
  for (const auto& w : b.manifest["warnings"]) warned |= w.get<std::string>().find("damaged") != std::string::npos;
  EXPECT_TRUE(warned);
  // A partial entry (no entry.json: its writer died) is not an entry.
  for (const auto& e : std::filesystem::directory_iterator(dir_ / "cache" / "entries"))
    std::filesystem::remove(e.path() / "entry.json");
  const RunOutcome c = run("c", {}, &cache);
  for (const auto& [stage, status] : cache_status(c))
    EXPECT_EQ(status, stage == "load" ? "not cacheable" : "computed") << stage;
}

TEST_F(CachedRunTest, TheCacheStaysWithinItsBoundDroppingTheLeastRecentlyUsed) {
  StageCache unbounded(dir_ / "cache", 0);
  run("a", {}, &unbounded);
  const std::uint64_t full = unbounded.size_bytes();
  ASSERT_GT(full, 100000u);  // the volume alone is 53 kB, masks and meshes more
  StageCache bounded(dir_ / "cache", full / 2);
  bounded.evict();
  EXPECT_LE(bounded.size_bytes(), full / 2);
  EXPECT_GT(bounded.size_bytes(), 0u);
  const RunOutcome b = run("b", {}, &bounded);
  EXPECT_LE(bounded.size_bytes(), full / 2);
  EXPECT_EQ(b.manifest["status"], "complete");
}

TEST_F(CachedRunTest, StageHashesFollowWhatEachStageReads) {
  auto hashes = [&](const std::vector<std::string>& sets) {
    ConfigOverrides o;
    o.sets = sets;
    return stage_hashes(load_pipeline(dir_ / "p.yaml", o), "input", "", {});
  };
  const auto a = hashes({"skin_surface.smoothing_iterations=20"});
  const auto b = hashes({"skin_surface.smoothing_iterations=5"});
  const auto c = hashes({"thresholds.air_tissue_hu=-300"});
  ASSERT_EQ(a.size(), 7u);
  // load hu thresholds skin_mask bone_mask skin_surface skeleton_surface
  EXPECT_EQ(a[4], b[4]);
  EXPECT_NE(a[5], b[5]);
  EXPECT_EQ(a[6], b[6]);
  EXPECT_EQ(a[1], c[1]);
  EXPECT_NE(a[2], c[2]);
  EXPECT_NE(a[6], c[6]);  // the skeleton is thresholded too
  EXPECT_NE(a[0], stage_hashes(load_pipeline(dir_ / "p.yaml"), "other input", "", {})[0]);
}

}  // namespace
}  // namespace ivorybill::pipeline
