// The rig stage run directly on the tiny phantom's true bone labels (every bone present, cavities filled):
// bones named, wing joint centres near the truth, unidentifiable joints written with centre null.
#include <gtest/gtest.h>

#include <map>

#include "core/atomic_file.h"
#include "io/slicer_markups.h"
#include "phantom/phantom.h"
#include "pipeline/artifact_store.h"
#include "pipeline/run_directory.h"
#include "pipeline/stages/stages.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

struct StageRun {
  nlohmann::json metrics = nlohmann::json::object();
  std::vector<std::string> warnings;
};

StageRun run_rig(const LabelMap& mask, const std::filesystem::path& truth, const std::filesystem::path& dir,
                 const std::string& landmarks = "") {
  const StageDefinition def = stages::rig_stage();
  ResolvedOptions options;
  for (const auto& spec : def.options) options.set(spec.key, spec.default_value);
  if (!landmarks.empty()) options.set("landmarks", std::string(landmarks));
  ArtifactStore artifacts;
  artifacts.put("bone_mask", mask);
  RunDirectory run_dir(dir, "test", "test", true);
  StageRun r;
  StageContext c{options, {}, truth, artifacts, run_dir, r.metrics, r.warnings, {}};
  def.run(c);
  return r;
}

TEST(RigStage, TinyPhantomTrueBonesGiveWingCentresNearTheTruth) {
  ivorybill::testing::ScratchDir dir;
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::tiny;
  const phantom::Phantom ph = phantom::make_phantom(po);
  write_file_atomic(dir / "truth.json", ph.truth.dump());
  LabelMap mask = ph.bones;
  for (auto& v : mask.voxels) v = v ? 1 : 0;
  // Automatic naming: whatever is not found is listed with centre null and a reason (checked below too).
  {
    const StageRun a = run_rig(mask, dir / "truth.json", dir / "auto");
    const auto joints = nlohmann::json::parse(read_file(dir / "auto" / "joints.json"));
    ASSERT_EQ(joints["joints"].size(), 6u);
    for (const auto& [name, j] : joints["joints"].items())
      EXPECT_EQ(j["centre"].is_null(), !j["identifiable"].get<bool>()) << name;
    EXPECT_EQ(a.metrics["bones_found"].get<int>(),
              nlohmann::json::parse(read_file(dir / "auto" / "bones.json"))["bones"].size());
  }
  // Landmarks: per bone, the bone voxel nearest its centroid, as 3D Slicer markups.
  const auto& g = mask.geometry;
  auto point = [&](std::size_t v) {
    const auto n = static_cast<std::int64_t>(v);
    return g.index_to_physical(glm::dvec3(n % g.dims[0], (n / g.dims[0]) % g.dims[1], n / (g.dims[0] * g.dims[1])));
  };
  std::map<int, std::pair<glm::dvec3, double>> centroid;
  for (std::size_t v = 0; v < ph.bones.voxels.size(); ++v)
    if (const int id = ph.bones.voxels[v]) centroid[id].first += point(v), centroid[id].second += 1.0;
  std::map<int, std::pair<double, glm::dvec3>> nearest;
  for (auto& [id, c] : centroid) c.first /= c.second, nearest[id] = {1e300, c.first};
  for (std::size_t v = 0; v < ph.bones.voxels.size(); ++v)
    if (const int id = ph.bones.voxels[v]) {
      const glm::dvec3 p = point(v);
      if (const double d = glm::length(p - centroid[id].first); d < nearest[id].first) nearest[id] = {d, p};
    }
  std::vector<io::MarkupPoint> marks;
  for (const auto& b : ph.truth["bones"])
    if (const auto it = nearest.find(b["id"].get<int>()); it != nearest.end())
      marks.push_back({b["name"].get<std::string>(), it->second.second});
  io::write_mrk_json(dir / "bones.mrk.json", marks, "bones");
  const StageRun r = run_rig(mask, dir / "truth.json", dir / "run", (dir / "bones.mrk.json").string());

  EXPECT_EQ(r.metrics["landmarks"].get<std::size_t>(), marks.size());
  EXPECT_GE(r.metrics["bones_named"].get<int>(), 30) << r.metrics.dump(1);
  const auto joints = nlohmann::json::parse(read_file(dir / "run" / "joints.json"));
  EXPECT_EQ(joints["units"], "mm");
  ASSERT_EQ(joints["joints"].size(), 6u);
  int identifiable = 0;
  for (const auto& [name, j] : joints["joints"].items()) {
    if (j["identifiable"].get<bool>()) {
      ++identifiable;
      ASSERT_TRUE(j["centre"].is_array()) << name;
      EXPECT_GT(j["sd_mm"].get<double>(), 0.0) << name;
      // Measured 1.1-1.9 mm (about a voxel of the tiny preset, 1.95 mm) on the true bone labels.
      EXPECT_LT(r.metrics["truth"]["joints"][name]["error_mm"].get<double>(), 4.0) << name;
    } else {
      EXPECT_TRUE(j["centre"].is_null()) << name;
      EXPECT_FALSE(j["reason"].get<std::string>().empty()) << name;
    }
  }
  EXPECT_EQ(identifiable, r.metrics["joints_identifiable"].get<int>());
  EXPECT_GE(identifiable, 4) << joints.dump(1);
  const auto sl = joints["joints"]["l_shoulder"];
  ASSERT_TRUE(sl["identifiable"].get<bool>()) << sl.dump();
  EXPECT_LT(r.metrics["truth"]["joints"]["l_shoulder"]["error_mm"].get<double>(), 3.0);
  EXPECT_EQ(r.metrics["truth"]["compared"].get<int>(), identifiable);
  // The wing centres alone do not make a rig (it needs the root and spine): a warning, no rig.json.
  EXPECT_FALSE(r.metrics["rig_built"].get<bool>());
  EXPECT_FALSE(std::filesystem::exists(dir / "run" / "rig.json"));
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.rfind("rig.json not written", 0) == 0;
  EXPECT_TRUE(warned);
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "joints.mrk.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "bones.json"));
}

}  // namespace
}  // namespace ivorybill::pipeline
