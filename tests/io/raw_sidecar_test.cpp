#include "io/raw_sidecar.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

const char* known_sidecar =
    R"({"dims": [4, 3, 2], "spacing": [0.5, 0.75, 2.0], "origin": [10, -20, 30],
        "direction": [0, 1, 0, -1, 0, 0, 0, 0, 1], "scalar_type": "int16", "endian": "little",
        "header_bytes": 0, "rescale_slope": 1, "rescale_intercept": 0})";

TEST(RawSidecar, ReadsValuesAndGeometryFromRawJson) {
  testing::ScratchDir dir;
  write_file(dir / "scan.raw", encode<std::int16_t>(known_voxels()));
  write_file(dir / "scan.raw.json", known_sidecar);
  ReadResult r = read_raw(dir / "scan.raw");
  expect_known_voxels(r.volume);
  expect_geometry_near(r.volume.geometry, known_geometry());
  EXPECT_EQ(r.header.format, VolumeFormat::raw);
}

TEST(RawSidecar, ScanJsonHeaderBytesBigEndianAndRescale) {
  testing::ScratchDir dir;
  std::vector<int> stored;
  for (auto v : known_voxels()) stored.push_back(v + 1000);
  write_file(dir / "scan.bin", "HDR!" + encode<std::uint16_t>(stored, true));
  write_file(dir / "scan.json", R"({"dims": [4, 3, 2], "spacing": [0.5, 0.75, 2], "scalar_type": "uint16",
                                    "endian": "big", "header_bytes": 4, "rescale_intercept": -1000})");
  ReadResult r = read_raw(dir / "scan.bin");
  expect_known_voxels(r.volume);
  EXPECT_EQ(r.volume.geometry.direction, glm::dmat3(1.0));
  EXPECT_EQ(r.header.rescale_intercept, -1000.0);
}

TEST(RawSidecar, OptionsRescaleAppliesWhenTheSidecarHasNone) {
  testing::ScratchDir dir;
  std::vector<int> stored;
  for (auto v : known_voxels()) stored.push_back(v + 1024);
  write_file(dir / "s.raw", encode<std::uint16_t>(stored));
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], "scalar_type": "uint16"})");
  ReadOptions o;
  o.rescale_intercept = -1024;
  o.spacing = glm::dvec3(0.5, 0.75, 2);  // replaces the missing spacing
  ReadResult r = read_raw(dir / "s.raw", o);
  expect_known_voxels(r.volume);
  EXPECT_EQ(r.volume.geometry.spacing, glm::dvec3(0.5, 0.75, 2));
}

TEST(RawSidecar, UnknownKeyIsNamedWithTheNearestValidKey) {
  testing::ScratchDir dir;
  write_file(dir / "s.raw", encode<std::int16_t>(known_voxels()));
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], "spacng": [1, 1, 1], "scalar_type": "int16"})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); },
                                  {"s.raw.json", "unknown key \"spacng\"", "did you mean \"spacing\""});
}

TEST(RawSidecar, WrongTypesAreNamed) {
  testing::ScratchDir dir;
  write_file(dir / "s.raw", encode<std::int16_t>(known_voxels()));
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], "spacing": "1 1 1", "scalar_type": "int16"})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); }, {"s.raw.json", "\"spacing\" is a string"});
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, "2"], "spacing": [1, 1, 1], "scalar_type": "int16"})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); }, {"s.raw.json", "\"dims\"[2] is a string"});
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "scalar_type": "int61"})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); }, {"\"scalar_type\" is \"int61\"", "int16"});
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "scalar_type": "int16", "endian": 1})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); }, {"\"endian\" is a number"});
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], )");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); }, {"s.raw.json", "not valid JSON"});
}

// Found by fuzzing (tests/fuzz/fuzz_raw_sidecar.cpp): a number beyond a double made nlohmann::json throw
// out_of_range, which escaped the reader instead of an InvalidInputError.
TEST(RawSidecar, NumberBeyondADoubleIsInvalidJson) {
  testing::ScratchDir dir;
  write_file(dir / "s.raw", encode<std::int16_t>(known_voxels()));
  write_file(dir / "s.raw.json", R"({"dims": [4, 3, 2], "spacing": [1, 1, 1e999], "scalar_type": "int16"})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); },
                                  {"s.raw.json: not valid JSON", "number overflow parsing '1e999'"});
}

TEST(RawSidecar, MissingSidecarAndMissingSpacing) {
  testing::ScratchDir dir;
  write_file(dir / "lone.raw", encode<std::int16_t>(known_voxels()));
  expect_error<IOError>([&] { read_raw(dir / "lone.raw"); }, {"lone.raw.json", "lone.json"});
  write_file(dir / "lone.json", R"({"dims": [4, 3, 2], "scalar_type": "int16"})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "lone.raw"); }, {"lone.json", "\"spacing\"", "required"});
}

TEST(RawSidecar, NonOrthonormalDirectionIsRejected) {
  testing::ScratchDir dir;
  write_file(dir / "s.raw", encode<std::int16_t>(known_voxels()));
  write_file(
      dir / "s.raw.json",
      R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "scalar_type": "int16", "direction": [1, 0, 0, 1, 0, 0, 0, 0, 1]})");
  expect_error<InvalidInputError>([&] { read_raw(dir / "s.raw"); }, {"s.raw.json", "not orthonormal"});
}

}  // namespace
}  // namespace ivorybill::io
