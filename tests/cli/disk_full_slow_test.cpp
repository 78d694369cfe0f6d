// A full disk: a run whose folder fills up fails cleanly (exit 1, the message names the file and the
// reason, nothing looks finished), and a stage cache that cannot store only costs the reuse. The full disk
// is a small tmpfs mounted for the test (root needed; otherwise the test is skipped and says why).
#include <sys/mount.h>
#include <unistd.h>

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/image.h"
#include "io/nrrd_writer.h"
#include "support/ball_scan.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

namespace fs = std::filesystem;
using ::testing::AnyOf;
using ::testing::HasSubstr;

class DiskFull : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "not root: the test mounts a small tmpfs as the full disk";
    fs::create_directories(dir_ / "full");
    if (::mount("tmpfs", (dir_ / "full").c_str(), "tmpfs", 0, "size=96k") != 0)
      GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
    mounted_ = true;
    testing::write_ball_scan(dir_ / "scan.nrrd");
    testing::write_text(dir_ / "p.yaml", testing::ball_pipeline("{smoothing_iterations: 0, decimate_reduction: 0}", false));
  }
  void TearDown() override {
    if (mounted_) ::umount2((dir_ / "full").c_str(), MNT_DETACH);
  }
  testing::ScratchDir dir_;
  bool mounted_ = false;
};

TEST_F(DiskFull, ARunThatFillsTheDiskFailsCleanly) {
  const auto r = testing::run_command(testing::ivorybill_bin().string() + " run " + (dir_ / "p.yaml").string() +
                                      " --out " + (dir_ / "full/run").string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("No space left on device"));
  EXPECT_THAT(r.output, HasSubstr((dir_ / "full/run").string()));
  // Nothing looks finished: no manifest, or one that says the run failed.
  const fs::path manifest = dir_ / "full/run/manifest.json";
  if (fs::exists(manifest)) EXPECT_EQ(nlohmann::json::parse(read_file(manifest))["status"], "failed");
  for (const auto& f : fs::recursive_directory_iterator(dir_ / "full"))
    EXPECT_NE(f.path().extension(), ".tmp") << f.path() << ": a temporary file left behind";
}

TEST_F(DiskFull, AStageCacheThatCannotStoreOnlyCostsTheReuse) {
  testing::write_text(dir_ / "s.yaml", "sweep: ball\npipeline: p.yaml\ngrid:\n  skeleton_surface.smoothing_iterations: [0, 10]\n"
                                       "cache: {dir: " + (dir_ / "full/cache").string() + "}\n");
  const auto r = testing::run_command(testing::ivorybill_bin().string() + " sweep " + (dir_ / "s.yaml").string() +
                                      " --out " + (dir_ / "out").string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = nlohmann::json::parse(read_file(dir_ / "out/runs/run-0000/manifest.json"));
  EXPECT_EQ(m["status"], "complete");
  bool refused = false;
  for (const auto& s : m["stages"]) refused |= s.value("cache", "").rfind("not cached:", 0) == 0;
  EXPECT_TRUE(refused) << m["stages"].dump();
}

}  // namespace
}  // namespace ivorybill
