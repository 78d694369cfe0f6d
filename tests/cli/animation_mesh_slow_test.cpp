// End to end, the animation-ready surfaces: pipelines/animation_mesh.yaml on the bundled sample, contour
// tiling through `--set surface.method=contour_tiling` on pipelines/reconstruct.yaml, and a lead pellet
// that must leave the skeleton elsewhere where it was. Asserts the accuracy targets where they are met and
// the measured values as regression bounds where they are not (said at each).
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "io/mesh_writer.h"
#include "support/test_support.h"
#include "surface/mesh_distance.h"

namespace ivorybill {
namespace {

using testing::run_command;

std::string ivb() { return testing::ivorybill_bin().string(); }
std::string pipeline(const char* name) { return (testing::source_dir() / "pipelines" / name).string(); }
nlohmann::json json_of(const std::filesystem::path& file) { return nlohmann::json::parse(read_file(file)); }

TEST(AnimationMeshPipeline, BundledSampleGivesMeshesThatPassTetgen) {
  testing::ScratchDir dir;
  // A manual edit as a user would add one (an erase box in a corner of the field, where nothing is).
  testing::write_text(dir / "edits.yaml",
                      "edits:\n  - action: erase\n    label: corner\n    frame: voxel\n"
                      "    box: {min: [0, 0, 0], max: [3, 3, 3]}\n");
  auto r = run_command(ivb() + " run " + pipeline("animation_mesh.yaml") + " --set feather_removal.edits_file=" +
                       (dir / "edits.yaml").string() + " --out " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = json_of(dir / "run/metrics.json");
  // The edits file is an input of the run: listed in the manifest with its sha256.
  const auto manifest = json_of(dir / "run/manifest.json");
  ASSERT_EQ(manifest["option_files"].size(), 1u);
  EXPECT_EQ(manifest["option_files"][0]["option"], "edits_file");
  EXPECT_EQ(manifest["option_files"][0]["sha256"].get<std::string>().size(), 64u);
  // Smoothing within its volume budget at the default settings (target 0.5 %).
  for (const char* s : {"skin_surface", "skeleton_surface"})
    EXPECT_LE(std::abs(m[s]["smoothing"]["relative_change"].get<double>()), 0.005) << s;
  // Both animation meshes are valid and pass TetGen -d; they are written for TetGen and Blender.
  for (const char* mesh : {"skin", "skeleton"}) {
    const auto& a = m["animation_mesh"][mesh];
    EXPECT_EQ(a["repair"]["closed"], true) << mesh;
    EXPECT_EQ(a["repair"]["manifold"], true) << mesh;
    EXPECT_EQ(a["repair"]["self_intersection_free"], true) << mesh;
    EXPECT_EQ(a["tetgen"]["self_intersection_free"], true) << mesh;
    EXPECT_TRUE(std::filesystem::exists(dir / "run" / (std::string(mesh) + "_animation.off"))) << mesh;
  }
  // After the symmetry stage the report colours each surface by its distance to its mirror image; the
  // phantom is bilateral but for its keel (yawed 4 degrees on purpose), so the skin's asymmetry is small.
  EXPECT_TRUE(std::filesystem::exists(dir / "run/report/distance_skin_mirror.png"));
  EXPECT_LT(m["qa_images"]["distance_to_mirror"]["skin"]["p95_mm"].get<double>(), 0.5);
  // The symmetry plane within 0.5 degree and 0.5 voxel of the truth.
  const auto& sym = m["symmetry"]["truth"];
  EXPECT_LE(sym["angle_deg"].get<double>(), 0.5);
  EXPECT_LE(std::abs(sym["offset_voxels"].get<double>()), 0.5);
}

TEST(AnimationMeshPipeline, ContourTilingOnTheReconstructPipeline) {
  testing::ScratchDir dir;
  auto r =
      run_command(ivb() + " run " + pipeline("reconstruct.yaml") +
                  " --set surface.method=contour_tiling --set qa_images.enabled=false --out " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = json_of(dir / "run/metrics.json");
  EXPECT_GT(m["skin_surface"]["contour_tiling"]["branchings"].get<int>(), 0);
  const auto& s = m["surface_metrics"];
  EXPECT_EQ(s["skin"]["closed"], true);
  EXPECT_EQ(s["skin"]["edge_manifold"], true);
  // Target: 95th-percentile distance to the true skin <= 0.75 voxel (measured 0.27 after smoothing).
  EXPECT_LE(s["truth"]["skin"]["distance"]["p95_voxels"].get<double>(), 0.75);
  EXPECT_EQ(s["skeleton"]["closed"], true);
}

// A pellet in the left forearm, with its streaks: the skeleton more than a few mm away from it is where it
// is without the pellet (target: within 0.5 voxel).
TEST(AnimationMeshPipeline, PelletLeavesTheSkeletonElsewhereUnchanged) {
  testing::ScratchDir dir;
  for (const char* variant : {"plain", "metal"}) {
    const std::string flags = std::string(variant) == "metal" ? " --metal" : "";
    auto p = run_command(ivb() + " phantom --preset sample" + flags + " --out " + (dir / variant).string());
    ASSERT_EQ(p.exit_code, 0) << p.output;
  }
  // The reconstruct chain with the metal stage before the masks; the thresholds fixed so both runs cut alike.
  std::string yaml = read_file(testing::source_dir() / "pipelines/reconstruct.yaml");
  yaml.replace(yaml.find("  skin_mask:"), 0, "  metal: {}\n");
  testing::write_text(dir / "metal.yaml", yaml);
  for (const char* variant : {"plain", "metal"}) {
    auto r = run_command(ivb() + " run " + (dir / "metal.yaml").string() + " --input " +
                         (dir / variant / "ct.nrrd").string() +
                         " --set thresholds.air_tissue_hu=-470 --set thresholds.tissue_bone_hu=520"
                         " --set qa_images.enabled=false --out " +
                         (dir / (std::string(variant) + "_run")).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto truth = json_of(dir / "metal/truth.json");
  const glm::dvec3 pellet(truth["metal"]["centre_mm"][0], truth["metal"]["centre_mm"][1],
                          truth["metal"]["centre_mm"][2]);
  const auto metal_found = json_of(dir / "metal_run/metrics.json")["metal"];
  EXPECT_EQ(metal_found["pieces"].size(), 1u);

  const TriMesh with_metal = io::read_mesh(dir / "metal_run/skeleton.vtp");
  const TriMesh without = io::read_mesh(dir / "plain_run/skeleton.vtp");
  surface::MeshDistanceOptions o;
  const auto d = surface::mesh_distance(with_metal, without, o);
  const double voxel = std::cbrt(1.04 * 1.04 * 1.6667);
  const double exclusion_mm = 5.0;  // the pellet (1.6 mm) and the slices it corrupts around it
  double worst = 0;
  std::size_t near = 0;
  for (std::size_t v = 0; v < with_metal.vertices.size(); ++v) {
    if (glm::distance(with_metal.vertices[v], pellet) < exclusion_mm) {
      ++near;
      continue;
    }
    worst = std::max(worst, d.vertex_distance_mm[v]);
  }
  std::printf("skeleton with vs without the pellet: largest distance %.3f voxel beyond %.0f mm (%zu vertices within)\n",
              worst / voxel, exclusion_mm, near);
  EXPECT_LE(worst, 0.5 * voxel);
}

// The thin-cortex bone mask (hysteresis) finds the wing bones whose sub-voxel shells the half-maximum
// threshold misses at the sample's 1 mm voxels (measured: 41/41 bones found against 38/41 with the threshold
// alone). The skeleton is solid (bone_mask.solid), so its volume is compared with the bones' envelope: -19.5 %
// at these voxels, where the threshold loses hollow cortices before any filling (docs/surfaces.md).
TEST(AnimationMeshPipeline, ThinCortexBoneMaskFindsEveryBone) {
  testing::ScratchDir dir;
  auto r = run_command(ivb() + " run " + pipeline("reconstruct.yaml") +
                       " --set bone_mask.thin_cortex_low_hu=250 --set qa_images.enabled=false --out " +
                       (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto metrics = json_of(dir / "run/metrics.json");
  const auto& truth = metrics["surface_metrics"]["truth"]["skeleton"];
  EXPECT_EQ(truth["bones_found"]["found"], 41);
  EXPECT_LT(std::abs(truth["volume_error_percent"].get<double>()), 25.0);
  auto bad = run_command(ivb() + " run " + pipeline("reconstruct.yaml") +
                         " --set bone_mask.thin_cortex_low_hu=900 --out " + (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_THAT(bad.output, ::testing::HasSubstr("thin_cortex_low_hu"));
}

}  // namespace
}  // namespace ivorybill
