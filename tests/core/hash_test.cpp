#include "core/hash.h"

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace ivorybill {
namespace {

TEST(Sha256, KnownDigests) {
  // FIPS 180-2 test vectors.
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, FileMatchesString) {
  testing::ScratchDir dir;
  std::string big(3 << 20, 'x');  // spans several read buffers
  testing::write_text(dir / "f", big);
  EXPECT_EQ(sha256_file(dir / "f"), sha256_hex(big));
}

}  // namespace
}  // namespace ivorybill
