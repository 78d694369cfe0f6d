#include "pipeline/run_directory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "support/test_support.h"

namespace ivorybill::pipeline {
namespace {

using ::testing::HasSubstr;

nlohmann::json finished(const std::string& config_hash, const RunDirectory& rd) {
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& o : rd.outputs()) outs.push_back({{"path", o.path}, {"sha256", o.sha256}, {"bytes", o.bytes}});
  return {{"status", "complete"}, {"config_hash", config_hash}, {"outputs", outs}};
}

TEST(RunDirectory, RecordsOutputsWithSha256AndSize) {
  ivorybill::testing::ScratchDir dir;
  RunDirectory rd(dir / "run", "hash-a", "test", false);
  rd.write_output("sub/a.txt", "hello");
  ASSERT_EQ(rd.outputs().size(), 1u);
  EXPECT_EQ(rd.outputs()[0].path, "sub/a.txt");
  EXPECT_EQ(rd.outputs()[0].bytes, 5u);
  EXPECT_EQ(rd.outputs()[0].sha256, sha256_hex("hello"));
  EXPECT_EQ(read_file(dir / "run/sub/a.txt"), "hello");
}

TEST(RunDirectory, SecondRunFailsAtOnceNamingTheFirst) {
  ivorybill::testing::ScratchDir dir;
  RunDirectory first(dir / "run", "hash-a", "ivorybill run first.yaml", false);
  try {
    RunDirectory second(dir / "run", "hash-a", "ivorybill run second.yaml", false);
    FAIL() << "two runs locked one directory";
  } catch (const IOError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is in use by another run"));
    EXPECT_THAT(e.what(), HasSubstr("ivorybill run first.yaml"));
  }
}

TEST(RunDirectory, LockIsReleasedWhenTheRunEnds) {
  ivorybill::testing::ScratchDir dir;
  { RunDirectory first(dir / "run", "hash-a", "first", false); }
  EXPECT_NO_THROW(RunDirectory(dir / "run", "hash-a", "second", false));
}

TEST(RunDirectory, FinishedRunOfAnotherConfigNeedsForce) {
  ivorybill::testing::ScratchDir dir;
  {
    RunDirectory rd(dir / "run", "hash-a", "first", false);
    rd.write_output("old.txt", "old");
    rd.write_manifest(finished("hash-a", rd));
  }
  ASSERT_FALSE(read_finished_manifest(dir / "run").is_null());
  try {
    RunDirectory rd(dir / "run", "hash-b", "second", false);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("holds a finished run of a different configuration"));
    EXPECT_THAT(e.what(), HasSubstr("--force"));
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "run/manifest.json"));  // refused: nothing touched
  RunDirectory forced(dir / "run", "hash-b", "third", true);
  EXPECT_FALSE(std::filesystem::exists(dir / "run/old.txt"));  // outputs of the replaced run removed
}

TEST(RunDirectory, ManifestIsRemovedWhileARunIsUnderWay) {
  // A run killed at any point after this constructor leaves no manifest, so it never looks finished.
  ivorybill::testing::ScratchDir dir;
  {
    RunDirectory rd(dir / "run", "hash-a", "first", false);
    rd.write_manifest(finished("hash-a", rd));
  }
  RunDirectory again(dir / "run", "hash-a", "again", false);
  EXPECT_FALSE(std::filesystem::exists(dir / "run/manifest.json"));
  EXPECT_TRUE(read_finished_manifest(dir / "run").is_null());
}

TEST(RunDirectory, OutputPathsCannotEscape) {
  ivorybill::testing::ScratchDir dir;
  RunDirectory rd(dir / "run", "hash-a", "t", false);
  EXPECT_THROW(rd.output_path("../outside.txt"), ConfigError);
  EXPECT_THROW(rd.output_path("a/../../outside.txt"), ConfigError);
  EXPECT_THROW(rd.output_path("/etc/passwd"), ConfigError);
  EXPECT_EQ(rd.output_path("a/../b.txt"), (dir.path() / "run/b.txt").lexically_normal());
}

// "link/h.csv" is inside lexically; with `link` a symlink out of the run directory it is not.
TEST(RunDirectory, OutputPathsCannotEscapeThroughASymlink) {
  ivorybill::testing::ScratchDir dir;
  RunDirectory rd(dir / "run", "hash-a", "t", false);
  std::filesystem::create_directories(dir / "elsewhere");
  std::filesystem::create_directory_symlink(dir / "elsewhere", dir / "run/link");
  try {
    rd.write_output("link/h.csv", "bins\n");
    ADD_FAILURE() << "wrote through the symlink";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("output 'link/h.csv' would be written to " +
                                               std::filesystem::canonical(dir / "elsewhere").string() + "/h.csv"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("outside the run directory"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "elsewhere/h.csv"));
  // A deeper folder under the link, which output_path would otherwise create outside, is refused too.
  EXPECT_THROW(rd.output_path("link/new/h.csv"), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(dir / "elsewhere/new"));
  // The output file itself a symlink out.
  ivorybill::testing::write_text(dir / "elsewhere/target.csv", "theirs\n");
  std::filesystem::create_symlink(dir / "elsewhere/target.csv", dir / "run/h.csv");
  EXPECT_THROW(rd.write_output("h.csv", "bins\n"), ConfigError);
  EXPECT_EQ(read_file(dir / "elsewhere/target.csv"), "theirs\n");
  // A symlink that stays inside the run directory is fine.
  std::filesystem::create_directories(dir / "run/real");
  std::filesystem::create_directory_symlink("real", dir / "run/inner");
  rd.write_output("inner/h.csv", "bins\n");
  EXPECT_EQ(read_file(dir / "run/real/h.csv"), "bins\n");
}

TEST(RunDirectory, InvalidManifestIsNotAFinishedRun) {
  ivorybill::testing::ScratchDir dir;
  ivorybill::testing::write_text(dir / "run/manifest.json", "{ truncated");
  EXPECT_TRUE(read_finished_manifest(dir / "run").is_null());
  ivorybill::testing::write_text(dir / "run/manifest.json", R"({"status": "failed", "config_hash": "x"})");
  EXPECT_TRUE(read_finished_manifest(dir / "run").is_null());
}

}  // namespace
}  // namespace ivorybill::pipeline
