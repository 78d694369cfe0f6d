#include "core/contained_path.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace ivorybill {
namespace {

namespace fs = std::filesystem;

TEST(ContainedPath, ComparesWholeComponentsWithSymlinksFollowed) {
  testing::ScratchDir dir;
  fs::create_directories(dir / "runs/a/sub");
  fs::create_directories(dir / "runs/ab");
  fs::create_directories(dir / "elsewhere");
  EXPECT_TRUE(lies_within(dir / "runs/a", dir / "runs/a"));
  EXPECT_TRUE(lies_within(dir / "runs/a/sub/not_yet/x.csv", dir / "runs/a"));
  EXPECT_TRUE(lies_within(dir / "runs/a/sub/../x.csv", dir / "runs/a/"));
  EXPECT_FALSE(lies_within(dir / "runs/ab/x.csv", dir / "runs/a"));  // a prefix of the name is not a folder
  EXPECT_FALSE(lies_within(dir / "runs/a/../ab/x.csv", dir / "runs/a"));
  fs::create_directory_symlink(dir / "elsewhere", dir / "runs/a/out");
  fs::create_directory_symlink("sub", dir / "runs/a/in");
  EXPECT_FALSE(lies_within(dir / "runs/a/out/x.csv", dir / "runs/a"));
  EXPECT_TRUE(lies_within(dir / "runs/a/in/x.csv", dir / "runs/a"));
  EXPECT_EQ(resolved_path(dir / "runs/a/out/new/x.csv"), fs::canonical(dir / "elsewhere") / "new/x.csv");
  // The folder itself reached through a symlink: both sides are resolved.
  fs::create_directory_symlink(dir / "runs/a", dir / "alias");
  EXPECT_TRUE(lies_within(dir / "runs/a/x.csv", dir / "alias"));
  EXPECT_TRUE(lies_within(dir / "alias/x.csv", dir / "runs/a"));
}

}  // namespace
}  // namespace ivorybill
