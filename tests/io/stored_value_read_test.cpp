#include "io/stored_value_read.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "io/nrrd_writer.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

// Four uint16 voxels beyond int16 (a micro-CT stack's grey values), as raw data with a JSON sidecar.
void write_uint16_raw(const std::filesystem::path& raw, const std::vector<int>& values, const std::string& extra = "") {
  write_file(raw, encode<std::uint16_t>(values));
  write_file(
      raw.string() + ".json",
      fmt::format(R"({{"dims": [{}, 1, 1], "spacing": [1, 1, 1], "scalar_type": "uint16"{}}})", values.size(), extra));
}

TEST(StoredValueRead, Uint16ValuesAboveInt16AreKeptExactly) {
  testing::ScratchDir dir;
  write_uint16_raw(dir / "s.raw", {0, 32767, 40000, 65535});
  StoredValueRead r = read_volume_values(dir / "s.raw");
  EXPECT_TRUE(r.lossless);
  EXPECT_EQ(r.code_offset, -32768);
  EXPECT_THAT(r.read.volume.voxels, ::testing::ElementsAre(-32768, -1, 40000 - 32768, 32767));
  EXPECT_DOUBLE_EQ(r.value_slope() * r.read.volume.voxels[2] + r.value_intercept(), 40000.0);
  EXPECT_DOUBLE_EQ(r.stored_of_value(40000), 40000.0);
  // No "taken as HU" warning: the values are stored values, to be calibrated.
  for (const auto& w : r.read.warnings) EXPECT_THAT(w, ::testing::Not(HasSubstr("taken as HU")));

  convert_values_to_hu(r, 0.08, -1024);  // stored = 12.5 (HU + 1024)
  EXPECT_THAT(r.read.volume.voxels, ::testing::ElementsAre(-1024, 1597, 2176, 4219));
  EXPECT_DOUBLE_EQ(r.read.header.rescale_slope, 0.08);
  EXPECT_DOUBLE_EQ(r.read.header.rescale_intercept, -1024.0);
}

// The sidecar's own rescale is the file's value map; the calibration applies on top of it.
TEST(StoredValueRead, FileRescaleIsTheValueMap) {
  testing::ScratchDir dir;
  write_uint16_raw(dir / "s.raw", {100, 50000}, R"(, "rescale_slope": 2, "rescale_intercept": -10)");
  StoredValueRead r = read_volume_values(dir / "s.raw");
  EXPECT_DOUBLE_EQ(r.file_slope, 2.0);
  EXPECT_DOUBLE_EQ(r.file_intercept, -10.0);
  EXPECT_DOUBLE_EQ(r.value_slope() * r.read.volume.voxels[1] + r.value_intercept(), 99990.0);
  convert_values_to_hu(r, 0.01, 0);
  EXPECT_THAT(r.read.volume.voxels, ::testing::ElementsAre(2, 1000));
  EXPECT_DOUBLE_EQ(r.read.header.rescale_slope, 0.02);
  EXPECT_DOUBLE_EQ(r.read.header.rescale_intercept, -0.1);
}

TEST(StoredValueRead, Int16NrrdIsReadAsItIsAndTheIdentityChangesNothing) {
  testing::ScratchDir dir;
  write_nrrd(dir / "v.nrrd", known_volume());
  StoredValueRead r = read_volume_values(dir / "v.nrrd");
  EXPECT_TRUE(r.lossless);
  EXPECT_EQ(r.code_offset, 0);
  convert_values_to_hu(r, 1, 0);
  expect_known_voxels(r.read.volume);
}

TEST(StoredValueRead, FloatValuesAreReadThroughTheRescale) {
  testing::ScratchDir dir;
  write_file(dir / "f.raw", encode<float>(std::vector<float>{-1000.4f, 60.6f}));
  write_file(dir / "f.raw.json", R"({"dims": [2, 1, 1], "spacing": [1, 1, 1], "scalar_type": "float32"})");
  StoredValueRead r = read_volume_values(dir / "f.raw");
  EXPECT_FALSE(r.lossless);
  EXPECT_THAT(r.read.volume.voxels, ::testing::ElementsAre(-1000, 61));
  EXPECT_DOUBLE_EQ(r.value_slope(), 1.0);
}

TEST(StoredValueRead, HuOutsideInt16NamesTheVoxelAndItsStoredValue) {
  testing::ScratchDir dir;
  write_uint16_raw(dir / "s.raw", {10, 65535});
  StoredValueRead r = read_volume_values(dir / "s.raw");
  try {
    convert_values_to_hu(r, 1.0, 0.0);
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s.raw: voxel 1 holds 65535"));
    EXPECT_THAT(e.what(), HasSubstr("65535 HU"));
  }
}

TEST(StoredValueRead, KeepingStoredValuesNeedsSixteenBitIntegers) {
  testing::ScratchDir dir;
  write_file(dir / "f.raw", encode<float>(std::vector<float>{1, 2}));
  write_file(dir / "f.raw.json", R"({"dims": [2, 1, 1], "spacing": [1, 1, 1], "scalar_type": "float32"})");
  ReadOptions o;
  o.keep_stored_values = true;
  try {
    read_volume(dir / "f.raw", o);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("float32 do not fit int16 exactly"));
  }
}

TEST(StoredValueRead, ZeroRescaleSlopeIsRefused) {
  testing::ScratchDir dir;
  write_uint16_raw(dir / "s.raw", {1, 2});
  ReadOptions o;
  o.rescale_slope = 0;
  EXPECT_THROW(read_volume_values(dir / "s.raw", o), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::io
