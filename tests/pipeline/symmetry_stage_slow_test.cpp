// The symmetry stage on the tiny phantom's surfaces (isosurfaces of the true distances): an asymmetric
// specimen (one wing raised 45 deg) completes with a warning, the regions and the picture, and can be
// mirrored; a half that set crooked gives an untrustworthy plane: a warning alone, a failure when mirroring
// is asked for; a shape without symmetry fails.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "../surface/slow/symmetry_phantom_meshes.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "pipeline/artifact_store.h"
#include "pipeline/run_directory.h"
#include "pipeline/stages/stages.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using surface::testing::PhantomSurfaces;
using ::testing::HasSubstr;

struct StageRun {
  nlohmann::json metrics = nlohmann::json::object();
  std::vector<std::string> warnings;
  TriMesh skin_after;
};

const PhantomSurfaces& spread() {
  static const PhantomSurfaces s = surface::testing::phantom_surfaces(phantom::Preset::tiny, phantom::Pose::spread);
  return s;
}

StageRun run_symmetry(const TriMesh& skin, const TriMesh& bone, const std::filesystem::path& dir,
                      const std::map<std::string, OptionValue>& set = {}) {
  const StageDefinition def = stages::symmetry_stage();
  ResolvedOptions options;
  for (const auto& spec : def.options) options.set(spec.key, spec.default_value);
  for (const auto& [k, v] : set) options.set(k, v);
  ArtifactStore artifacts;
  Volume volume;  // the stage reads only the grid, for the voxel size
  volume.geometry.spacing = glm::dvec3(spread().voxel_mm);
  volume.geometry.dims = {1, 1, 1};
  artifacts.put("volume", volume);
  artifacts.put("skin_mesh", skin);
  artifacts.put("skeleton_mesh", bone);
  RunDirectory run_dir(dir, "test", "test", true);
  StageRun r;
  StageContext c{options, {}, {}, artifacts, run_dir, r.metrics, r.warnings, {}};
  def.run(c);
  r.skin_after = artifacts.get<TriMesh>("skin_mesh");
  return r;
}

bool any_contains(const std::vector<std::string>& v, const std::string& part) {
  for (const auto& s : v)
    if (s.find(part) != std::string::npos) return true;
  return false;
}

TEST(SymmetryStage, AsymmetricSpecimenWarnsReportsRegionsAndMirrors) {
  ivorybill::testing::ScratchDir dir;
  const PhantomSurfaces& s = spread();
  const TriMesh skin = surface::testing::wing_turned(s.skin, s.left_shoulder, s.left, s.anterior, 45.0);
  const TriMesh bone = surface::testing::wing_turned(s.bone, s.left_shoulder, s.left, s.anterior, 45.0);
  const StageRun r = run_symmetry(skin, bone, dir / "run", {{"mirror", std::string("left_from_right")}});
  const auto& m = r.metrics;
  EXPECT_EQ(m["trust"]["trustworthy"], true);
  EXPECT_GT(m["plane"]["normal"][0].get<double>(), 0.9999);  // the true plane is x = 0 (normal +x)
  EXPECT_LT(std::abs(m["plane"]["point_mm"][0].get<double>()), 0.5 * s.voxel_mm);
  EXPECT_TRUE(any_contains(r.warnings, "the specimen is asymmetric")) << ::testing::PrintToString(r.warnings);
  const auto& regions = m["asymmetry"]["skin"]["regions"];
  EXPECT_GT(regions["area_fraction_beyond"].get<double>(), 0.2);
  ASSERT_FALSE(regions["regions"].empty());
  EXPECT_GT(regions["regions"][0]["area_mm2"].get<double>(), 1000.0);
  // symmetry.json carries the same; the mirrored meshes replace the artifacts.
  const auto doc = nlohmann::json::parse(read_file(dir / "run/symmetry.json"));
  EXPECT_EQ(doc["version"], 2);
  EXPECT_TRUE(doc["asymmetry"]["skin"].contains("regions"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run/skin_mirrored.vtp"));
  EXPECT_NE(r.skin_after.vertices.size(), skin.vertices.size());
  // The picture, listed for the report (a display is started when there is none).
  ASSERT_EQ(m["images"].size(), 1u);
  EXPECT_EQ(m["images"][0]["file"], "symmetry_asymmetry.png");
  EXPECT_TRUE(std::filesystem::exists(dir / "run/report/symmetry_asymmetry.png"));
  if (const char* keep = std::getenv("IVORYBILL_QA_KEEP"))  // to look at it, as the qa tests keep theirs
    std::filesystem::copy_file(dir / "run/report/symmetry_asymmetry.png",
                               std::filesystem::path(keep) / "symmetry_stage_wing_raised_45.png",
                               std::filesystem::copy_options::overwrite_existing);
}

TEST(SymmetryStage, UntrustworthyPlaneWarnsAndRefusesToMirror) {
  ivorybill::testing::ScratchDir dir;
  const PhantomSurfaces& s = spread();
  const double shoulder = glm::dot(s.left_shoulder - s.truth_plane.point, s.left);
  auto shear = [&](TriMesh m) {  // the left half set crooked: 0 at the midline, 2 voxels dorsal at the shoulder
    for (auto& v : m.vertices) {
      const double lateral = glm::dot(v - s.truth_plane.point, s.left);
      if (lateral > 0.0) v += 2.0 * s.voxel_mm * std::min(1.0, lateral / shoulder) * s.dorsal;
    }
    return m;
  };
  const TriMesh skin = shear(s.skin), bone = shear(s.bone);
  const StageRun r = run_symmetry(skin, bone, dir / "plain", {{"picture", false}});
  EXPECT_EQ(r.metrics["trust"]["trustworthy"], false);
  EXPECT_TRUE(any_contains(r.warnings, "not trustworthy")) << ::testing::PrintToString(r.warnings);
  try {
    run_symmetry(skin, bone, dir / "mirror", {{"picture", false}, {"mirror", std::string("left_from_right")}});
    FAIL() << "mirroring with an untrustworthy plane did not fail";
  } catch (const SolverError& e) {
    EXPECT_THAT(e.what(), HasSubstr("not trustworthy"));
    EXPECT_THAT(e.what(), HasSubstr("max_inlier_rms_voxels"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "mirror/skin_mirrored.vtp"));
}

}  // namespace
}  // namespace ivorybill::pipeline
