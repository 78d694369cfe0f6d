#include <unistd.h>

#include <chrono>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hash.h"
#include "io/mesh_writer.h"
#include "io/volume_reader.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

using ::testing::HasSubstr;
using testing::run_command;

std::string ivb() { return testing::ivorybill_bin().string(); }

TEST(Cli, EveryCommandHasHelp) {
  for (const char* sub : {"run", "plan", "validate", "phantom"}) {
    auto r = run_command(ivb() + " " + sub + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub << r.output;
    EXPECT_THAT(r.output, HasSubstr("Usage")) << sub;
  }
  EXPECT_EQ(run_command(ivb() + " --help").exit_code, 0);
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run_command(ivb()).exit_code, 2);
  EXPECT_EQ(run_command(ivb() + " frobnicate").exit_code, 2);
  EXPECT_EQ(run_command(ivb() + " run").exit_code, 2);  // PIPELINE missing
  auto r = run_command(ivb() + " phantom --preset huge --out /nonexistent-never");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("tiny"));
}

class CliRun : public ::testing::Test {
 protected:
  void SetUp() override {
    auto r = run_command(ivb() + " phantom --preset tiny --out " + (dir_ / "phantom").string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    testing::write_text(dir_ / "p.yaml",
                        "pipeline: reconstruct\ninput: phantom/ct.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n");
  }
  testing::ScratchDir dir_;
};

TEST_F(CliRun, PhantomWritesVolumesAndTruth) {
  for (const char* f : {"ct.nrrd", "labels_tissue.nrrd", "labels_bones.nrrd", "truth.json"})
    EXPECT_TRUE(std::filesystem::exists(dir_ / "phantom" / f)) << f;
  auto truth = nlohmann::json::parse(read_file(dir_ / "phantom/truth.json"));
  EXPECT_TRUE(truth.contains("joints"));
  EXPECT_TRUE(truth.contains("bones"));
}

TEST_F(CliRun, ValidatePlanAndRunSucceed) {
  auto v = run_command(ivb() + " validate " + (dir_ / "p.yaml").string());
  EXPECT_EQ(v.exit_code, 0) << v.output;
  EXPECT_THAT(v.output, HasSubstr("valid"));
  auto p = run_command(ivb() + " plan " + (dir_ / "p.yaml").string());
  EXPECT_EQ(p.exit_code, 0) << p.output;
  EXPECT_THAT(p.output, HasSubstr("estimated peak memory"));
  EXPECT_THAT(p.output, HasSubstr("hu_statistics"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "run"));

  auto r = run_command(ivb() + " run " + (dir_ / "p.yaml").string() + " --out " + (dir_ / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("report/index.html"));
  auto m = nlohmann::json::parse(read_file(dir_ / "run/manifest.json"));
  EXPECT_EQ(m["status"], "complete");
  for (const auto& o : m["outputs"]) EXPECT_EQ(o["sha256"], sha256_file(dir_ / "run" / o["path"].get<std::string>()));
}

TEST_F(CliRun, ConfigErrorsExitWithTwoAndNameTheSpot) {
  testing::write_text(dir_ / "bad.yaml",
                      "pipeline: r\ninput: phantom/ct.nrrd\nstages:\n  load: {}\n  hu_statistics: {bin_widht_hu: 5}\n");
  auto r = run_command(ivb() + " validate " + (dir_ / "bad.yaml").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("bad.yaml:5: stages.hu_statistics.bin_widht_hu"));
  EXPECT_THAT(r.output, HasSubstr("did you mean bin_width_hu?"));
  auto s = run_command(ivb() + " run " + (dir_ / "p.yaml").string() + " --set hu_statistics.bin_width_hu=no --out " +
                       (dir_ / "run").string());
  EXPECT_EQ(s.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "run/manifest.json"));
}

TEST_F(CliRun, DataErrorsExitWithOneAndLeaveNoFinishedRun) {
  testing::write_text(dir_ / "phantom/ct.nrrd",
                      "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\nshort");
  auto r = run_command(ivb() + " run " + (dir_ / "p.yaml").string() + " --out " + (dir_ / "run").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ct.nrrd"));
  // The header check may refuse before the run starts (no manifest) or the read may fail during the run
  // (a manifest whose status says so); either way nothing looks finished.
  if (std::filesystem::exists(dir_ / "run/manifest.json")) {
    auto m = nlohmann::json::parse(read_file(dir_ / "run/manifest.json"));
    EXPECT_EQ(m["status"], "failed");
  }
}

TEST_F(CliRun, InputOverrideAndOtherConfigNeedsForce) {
  auto out = " --out " + (dir_ / "run").string();
  ASSERT_EQ(run_command(ivb() + " run " + (dir_ / "p.yaml").string() + out).exit_code, 0);
  auto r = run_command(ivb() + " run " + (dir_ / "p.yaml").string() + " --set hu_statistics.bin_width_hu=20" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr("--force"));
  EXPECT_EQ(
      run_command(ivb() + " run " + (dir_ / "p.yaml").string() + " --set hu_statistics.bin_width_hu=20 --force" + out)
          .exit_code,
      0);
  auto missing =
      run_command(ivb() + " plan " + (dir_ / "p.yaml").string() + " --input " + (dir_ / "nope.nrrd").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.output, HasSubstr("nope.nrrd does not exist"));
}

// Ten anchors aliasing each other nine times (9^10 nodes) once kept `run` busy for good: now refused at
// once as a configuration error naming the file and the limit. `timeout` ends a reader that hangs.
TEST_F(CliRun, AliasBombIsRefusedAtOnce) {
  std::string yaml =
      "pipeline: reconstruct\ninput: phantom/ct.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n"
      "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int n = 1; n < 10; ++n) {
    yaml += "a" + std::to_string(n) + ": &a" + std::to_string(n) + " [";
    for (int m = 0; m < 9; ++m) yaml += std::string(m ? ", " : "") + "*a" + std::to_string(n - 1);
    yaml += "]\n";
  }
  testing::write_text(dir_ / "bomb.yaml", yaml);
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_command("timeout -k 2 20 " + ivb() + " run " + (dir_ / "bomb.yaml").string() + " --out " +
                       (dir_ / "run").string());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_LT(seconds, 5.0);
  EXPECT_THAT(r.output, HasSubstr("bomb.yaml:"));
  EXPECT_THAT(r.output, HasSubstr("expands to more than 100000 nodes"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "run/manifest.json"));
}

// An output named through a symlink out of the run directory is refused; nothing is written outside and
// the run's manifest says it failed.
TEST_F(CliRun, OutputThroughASymlinkOutOfTheRunDirectoryIsRefused) {
  std::filesystem::create_directories(dir_ / "run");
  std::filesystem::create_directories(dir_ / "elsewhere");
  std::filesystem::create_directory_symlink(dir_ / "elsewhere", dir_ / "run/link");
  auto r = run_command(ivb() + " run " + (dir_ / "p.yaml").string() +
                       " --set hu_statistics.histogram_file=link/h.csv --out " + (dir_ / "run").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("output 'link/h.csv' would be written to"));
  EXPECT_THAT(r.output, HasSubstr("outside the run directory"));
  EXPECT_TRUE(std::filesystem::is_empty(dir_ / "elsewhere"));
  auto m = nlohmann::json::parse(read_file(dir_ / "run/manifest.json"));
  EXPECT_EQ(m["status"], "failed");
}

// `plan` reads headers only: a 1024 x 1024 x 1125 int16 volume (2.4 GB, the thesis head scan's size)
// as a sparse file, planned in under a second.
TEST(CliPlan, ThesisHeadScanHeaderPlansQuickly) {
  testing::ScratchDir dir;
  const std::string header =
      "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 1024 1024 1125\n"
      "space directions: (0.098,0,0) (0,0.098,0) (0,0,0.089)\nspace origin: (0,0,0)\nendian: little\nencoding: raw\n\n";
  testing::write_text(dir / "head.nrrd", header);
  std::filesystem::resize_file(dir / "head.nrrd", header.size() + 1024ull * 1024 * 1125 * 2);  // sparse: no disk used
  testing::write_text(dir / "p.yaml", "pipeline: r\ninput: head.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n");
  auto t0 = std::chrono::steady_clock::now();
  auto r = run_command(ivb() + " plan " + (dir / "p.yaml").string());
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1024 x 1024 x 1125"));
  // A guard against a hang, not a benchmark: a plan reads the header only and answers in well under a
  // second; 10 s leaves room for a loaded shared machine (the process start included).
  EXPECT_LT(seconds, 10.0);
}

}  // namespace
}  // namespace ivorybill

namespace ivorybill {
namespace {

// The README's main job on the bundled sample: a run directory whose manifest checks out.
TEST(CliSample, ReconstructPipelineOnTheBundledSample) {
  testing::ScratchDir dir;
  auto r = run_command(ivb() + " run " + (testing::source_dir() / "pipelines/reconstruct.yaml").string() + " --out " +
                       (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto m = nlohmann::json::parse(read_file(dir / "run/manifest.json"));
  EXPECT_EQ(m["status"], "complete");
  EXPECT_EQ(m["input"]["files"][0]["sha256"],
            sha256_file(testing::source_dir() / "data_samples/phantom_sample/tucked/ct.nrrd"));
  for (const auto& o : m["outputs"])
    EXPECT_EQ(o["sha256"], sha256_file(dir / "run" / o["path"].get<std::string>())) << o["path"];
  auto metrics = nlohmann::json::parse(read_file(dir / "run/metrics.json"));
  // The sample specimen is mostly air with a body of soft tissue and bone (truth.json has the volumes).
  const auto& bands = metrics["hu_statistics"]["band_fractions"];
  EXPECT_GT(bands["air"].get<double>(), 0.5);
  EXPECT_GT(bands["soft_tissue"].get<double>(), 0.01);
  EXPECT_GT(bands["bone"].get<double>(), 0.0005);

  // `ivorybill report` rebuilds the same page from the run directory's files, and the manifest still checks out.
  const std::string page = read_file(dir / "run/report/index.html");
  EXPECT_THAT(page, HasSubstr("view_dorsal.png"));
  EXPECT_THAT(page, HasSubstr("slice_sagittal_"));
  std::filesystem::remove(dir / "run/report/index.html");
  auto rebuilt = run_command(ivb() + " report " + (dir / "run").string());
  ASSERT_EQ(rebuilt.exit_code, 0) << rebuilt.output;
  const std::string again = read_file(dir / "run/report/index.html");
  for (const char* part : {"view_dorsal.png", "slice_sagittal_", "histogram.png", "skin_surface", "<svg"})
    EXPECT_THAT(again, HasSubstr(part)) << part;
  m = nlohmann::json::parse(read_file(dir / "run/manifest.json"));
  for (const auto& o : m["outputs"])
    EXPECT_EQ(o["sha256"], sha256_file(dir / "run" / o["path"].get<std::string>())) << o["path"];
  EXPECT_EQ(run_command(ivb() + " report " + (dir / "nowhere").string()).exit_code, 1);

  // Two runs side by side: a different bone threshold shows in the configuration, the metrics and the pictures.
  auto other = run_command(
      ivb() + " run " + (testing::source_dir() / "pipelines/reconstruct.yaml").string() +
      " --set thresholds.tissue_bone_hu=400 --set qa_images.all_views=false --set qa_images.reference_run=" +
      (dir / "run").string() + " --out " + (dir / "other").string());
  ASSERT_EQ(other.exit_code, 0) << other.output;
  // Its surfaces coloured by their signed distance to the first run's: the skin is the same surface (same
  // skin threshold), the skeleton moved out with the lower bone threshold.
  const auto other_metrics = nlohmann::json::parse(read_file(dir / "other/metrics.json"));
  const auto& to_reference = other_metrics["qa_images"]["distance_to_reference"];
  EXPECT_LT(to_reference["skin"]["max_mm"].get<double>(), 1e-6);
  EXPECT_GT(to_reference["skeleton"]["signed_mean_mm"].get<double>(), 0.05);
  EXPECT_TRUE(std::filesystem::exists(dir / "other/report/distance_skeleton_reference.png"));
  auto cmp = run_command(ivb() + " report " + (dir / "run").string() + " " + (dir / "other").string() + " --out " +
                         (dir / "cmp").string());
  ASSERT_EQ(cmp.exit_code, 0) << cmp.output;
  EXPECT_THAT(cmp.output, HasSubstr("pictures compared"));
  const std::string comparison = read_file(dir / "cmp/index.html");
  EXPECT_THAT(comparison, HasSubstr("tissue_bone_hu"));
  EXPECT_THAT(comparison, HasSubstr("difference_view_dorsal.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cmp/difference_view_dorsal.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cmp/a/view_dorsal.png"));

  // The surfaces lie inside the scanned field (a smoothing fault once threw specks hundreds of mm away).
  const auto& g = metrics["load"]["geometry"];
  for (const char* f : {"skin.vtp", "skeleton.vtp"}) {
    TriMesh mesh = io::read_mesh(dir / "run" / f);
    ASSERT_FALSE(mesh.empty()) << f;
    for (int a = 0; a < 3; ++a) {
      const double lo = g["origin_mm_lps"][a].get<double>(), hi = lo + g["extent_mm"][a].get<double>();
      for (const auto& v : mesh.vertices)
        ASSERT_TRUE(v[a] >= lo - 1 && v[a] <= hi + 1) << f << " axis " << a << ": " << v[a];
    }
  }
  // The accuracy targets of the reconstruction on the sample (thresholds chosen automatically).
  const auto& truth = metrics["surface_metrics"]["truth"];
  EXPECT_LE(truth["skin"]["distance"]["mean_voxels"].get<double>(), 0.25);
  EXPECT_LE(truth["skin"]["distance"]["p95_voxels"].get<double>(), 0.5);
  EXPECT_LE(std::abs(truth["skin"]["volume_error_percent"].get<double>()), 1.0);
  EXPECT_EQ(metrics["surface_metrics"]["skin"]["closed"], true);
}

}  // namespace
}  // namespace ivorybill

namespace ivorybill {
namespace {

// data_samples/phantom_sample is what `ivorybill phantom --preset sample` makes today: if the phantom
// changes, this fails until the sample is regenerated (see data_samples/README.md).
TEST(CliSample, BundledSampleMatchesTheCurrentPhantom) {
  testing::ScratchDir dir;
  auto r = run_command(ivb() + " phantom --preset sample --pose tucked --seed 1 --out " + (dir / "s").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto committed = testing::source_dir() / "data_samples/phantom_sample/tucked";
  for (const char* f : {"truth.json", "truth_rig.json"})
    EXPECT_EQ(nlohmann::json::parse(read_file(dir / "s" / f)), nlohmann::json::parse(read_file(committed / f))) << f;
  for (const char* f : {"ct.nrrd", "labels_tissue.nrrd", "labels_bones.nrrd"}) {
    io::ReadResult made = io::read_volume(dir / "s" / f), bundled = io::read_volume(committed / f);
    EXPECT_TRUE(made.volume.geometry.same_grid(bundled.volume.geometry)) << f;
    EXPECT_TRUE(made.volume.voxels == bundled.volume.voxels) << f;
  }
}

}  // namespace
}  // namespace ivorybill

namespace ivorybill {
namespace {

// Bad reconstruction settings fail with exit 1 and a message that says what and why; nothing that looks
// finished and no empty mesh is left.
class CliReconstructBadInput : public ::testing::Test {
 protected:
  testing::CommandResult run_with(const std::string& sets) {
    return run_command(ivb() + " run " + (testing::source_dir() / "pipelines/reconstruct.yaml").string() +
                       " --set qa_images.enabled=false " + sets + " --out " + (dir_ / "run").string());
  }
  void expect_failed_run() {
    EXPECT_FALSE(std::filesystem::exists(dir_ / "run/skin.vtp") &&
                 std::filesystem::file_size(dir_ / "run/skin.vtp") == 0);
    if (std::filesystem::exists(dir_ / "run/manifest.json")) {
      EXPECT_EQ(nlohmann::json::parse(read_file(dir_ / "run/manifest.json"))["status"], "failed");
    }
  }
  testing::ScratchDir dir_;
};

TEST_F(CliReconstructBadInput, ThresholdThatSelectsNothing) {
  auto r = run_with("--set thresholds.air_tissue_hu=3000 --set thresholds.tissue_bone_hu=3050");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("threshold 3000 HU selects 0"));
  EXPECT_THAT(r.output, HasSubstr("range"));
  expect_failed_run();
}

TEST_F(CliReconstructBadInput, DecimationTargetLargerThanTheMesh) {
  auto r = run_with("--set skin_surface.target_triangles=900000000");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("900000000"));
  expect_failed_run();
}

TEST_F(CliReconstructBadInput, VolumeWithoutSoftTissuePeak) {
  // Air and a block of bone, nothing in between: no soft-tissue peak to suggest a threshold from.
  const std::string header =
      "NRRD0004\ntype: short\ndimension: 3\nsizes: 16 16 16\nspacing: 1 1 1\nencoding: raw\nendian: little\n\n";
  std::vector<std::int16_t> v(16 * 16 * 16, -1000);
  for (int k = 4; k < 12; ++k)
    for (int j = 4; j < 12; ++j)
      for (int i = 4; i < 12; ++i) v[(k * 16 + j) * 16 + i] = 1200;
  testing::write_text(dir_ / "scan.nrrd", header + std::string(reinterpret_cast<const char*>(v.data()), v.size() * 2));
  auto r = run_command(ivb() + " run " + (testing::source_dir() / "pipelines/reconstruct.yaml").string() + " --input " +
                       (dir_ / "scan.nrrd").string() + " --out " + (dir_ / "run").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("soft-tissue peak"));
  expect_failed_run();
}

}  // namespace
}  // namespace ivorybill

namespace ivorybill {
namespace {

// No display and no Xvfb: the data outputs are still written, the run finishes, and the report says
// which pictures are missing and how to run headless.
TEST(CliSample, NoDisplayStillWritesDataAndMarksTheReportIncomplete) {
  testing::ScratchDir dir;
  auto r = run_command("env -u DISPLAY IVORYBILL_XVFB=/nonexistent/Xvfb " + ivb() + " run " +
                       (testing::source_dir() / "pipelines/reconstruct.yaml").string() +
                       " --set qa_images.slices_per_axis=1" + " --out " + (dir / "run").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto m = nlohmann::json::parse(read_file(dir / "run/manifest.json"));
  EXPECT_EQ(m["status"], "complete");
  ASSERT_EQ(m["warnings"].size(), 1u);
  EXPECT_THAT(m["warnings"][0].get<std::string>(), HasSubstr("xvfb-run"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run/skin.vtp"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run/report/histogram.png"));  // drawn without a display
  EXPECT_FALSE(std::filesystem::exists(dir / "run/report/view_dorsal.png"));
  EXPECT_THAT(read_file(dir / "run/report/index.html"), HasSubstr("Report incomplete"));
}

}  // namespace
}  // namespace ivorybill
