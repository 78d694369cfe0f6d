#include "io/voxel_conversion.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::io {
namespace {

TEST(VoxelConversion, AppliesSlopeInterceptAndRounds) {
  std::uint16_t stored[3] = {0, 1024, 1500};
  std::int16_t hu[3];
  convert_to_hu(stored, ScalarType::uint16, false, 3, 1.0, -1024.0, hu, "f");
  EXPECT_EQ(hu[0], -1024);
  EXPECT_EQ(hu[1], 0);
  EXPECT_EQ(hu[2], 476);
  float f[2] = {12.4f, -0.6f};
  convert_to_hu(f, ScalarType::float32, false, 2, 1.0, 0.0, hu, "f");
  EXPECT_EQ(hu[0], 12);
  EXPECT_EQ(hu[1], -1);
}

TEST(VoxelConversion, SwapsBigEndian) {
  unsigned char be[2] = {0x01, 0x02};  // 0x0102 = 258 big-endian
  std::int16_t hu;
  convert_to_hu(be, ScalarType::int16, true, 1, 1.0, 0.0, &hu, "f");
  EXPECT_EQ(hu, 258);
}

TEST(VoxelConversion, RejectsNanInfAndOutOfRange) {
  float bad[2] = {1.0f, std::numeric_limits<float>::quiet_NaN()};
  std::int16_t hu[2];
  try {
    convert_to_hu(bad, ScalarType::float32, false, 2, 1.0, 0.0, hu, "scan.nii", 100);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("scan.nii: voxel 101"), std::string::npos) << e.what();
  }
  float inf = std::numeric_limits<float>::infinity();
  EXPECT_THROW(convert_to_hu(&inf, ScalarType::float32, false, 1, 1.0, 0.0, hu, "f"), InvalidInputError);
  std::uint16_t big = 60000;
  EXPECT_THROW(convert_to_hu(&big, ScalarType::uint16, false, 1, 1.0, 0.0, hu, "f"), InvalidInputError);
}

TEST(VoxelConversion, DimensionChecks) {
  EXPECT_EQ(checked_voxel_bytes("f", "sizes", {2, 3, 4}, 2), 48u);
  EXPECT_THROW(checked_voxel_bytes("f", "sizes", {0, 3, 4}, 2), InvalidInputError);
  EXPECT_THROW(checked_voxel_bytes("f", "sizes", {1 << 20, 1 << 20, 1 << 20}, 2), InvalidInputError);
  EXPECT_THROW(check_memory_for("f", 1ull << 50, 0), ResourceError);
}

}  // namespace
}  // namespace ivorybill::io
