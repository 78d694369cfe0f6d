#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

std::size_t files_in(const std::filesystem::path& dir) {
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator(dir), {}));
}

TEST(AtomicFile, WritesAndReplacesWholeFile) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "a.txt", "first");
  write_file_atomic(dir / "a.txt", "second version");
  EXPECT_EQ(read_file(dir / "a.txt"), "second version");
  EXPECT_EQ(files_in(dir.path()), 1u);  // no temporary left behind
}

TEST(AtomicFile, UncommittedWriterLeavesDestinationUntouched) {
  testing::ScratchDir dir;
  write_file_atomic(dir / "a.txt", "kept");
  {
    AtomicFileWriter w(dir / "a.txt");
    w.write("half written");
  }  // destroyed without commit, as when a stage throws
  EXPECT_EQ(read_file(dir / "a.txt"), "kept");
  EXPECT_EQ(files_in(dir.path()), 1u);
}

TEST(AtomicFile, MissingFolderIsAnIOError) {
  testing::ScratchDir dir;
  EXPECT_THROW(write_file_atomic(dir / "no" / "such" / "a.txt", "x"), IOError);
  EXPECT_THROW(read_file(dir / "missing.txt"), IOError);
}

}  // namespace
}  // namespace ivorybill
