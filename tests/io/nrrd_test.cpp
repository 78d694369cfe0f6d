#include "io/nrrd.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "io/nrrd_writer.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

// A NRRD header for the known volume; `extra` lines are added before the blank line.
std::string known_header(const std::string& encoding, const std::string& space = "left-posterior-superior",
                         const std::string& extra = "") {
  return "NRRD0004\n"
         "# a comment\n"
         "type: short\n"
         "dimension: 3\n"
         "space: " +
         space +
         "\n"
         "sizes: 4 3 2\n"
         "space directions: (0,0.5,0) (-0.75,0,0) (0,0,2)\n"
         "kinds: domain domain domain\n"
         "endian: little\n"
         "encoding: " +
         encoding +
         "\n"
         "space origin: (10,-20,30)\n" +
         extra;
}

TEST(Nrrd, AttachedRawGivesValuesAndLpsGeometry) {
  testing::ScratchDir dir;
  write_file(dir / "a.nrrd", known_header("raw", "left-posterior-superior", "scanner:=Skyscan 1173\n") + "\n" +
                                 encode<std::int16_t>(known_voxels()));
  ReadResult r = read_nrrd(dir / "a.nrrd");
  expect_known_voxels(r.volume);
  expect_geometry_near(r.volume.geometry, known_geometry());
  EXPECT_EQ(r.header.scalar_type, "int16");
  EXPECT_FALSE(r.header.compressed);
  EXPECT_TRUE(r.warnings.empty());
  NrrdHeader h = parse_nrrd_header(dir / "a.nrrd");
  ASSERT_EQ(h.key_values.size(), 1u);
  EXPECT_EQ(h.key_values[0].first, "scanner");
  EXPECT_EQ(h.key_values[0].second, "Skyscan 1173");
}

TEST(Nrrd, AttachedGzipAndBigEndianUnsigned) {
  testing::ScratchDir dir;
  std::vector<int> plus(24);
  for (int n = 0; n < 24; ++n) plus[n] = known_voxels()[n] + 1024;  // stored uint16 = HU + 1024
  std::string header = known_header("gzip");
  header.replace(header.find("type: short"), 11, "type: unsigned short");
  header.replace(header.find("endian: little"), 14, "endian: big");
  write_file(dir / "b.nrrd", header + "\n" + compress(encode<std::uint16_t>(plus, true)));
  ReadOptions o;
  o.rescale_intercept = -1024;
  ReadResult r = read_nrrd(dir / "b.nrrd", o);
  expect_known_voxels(r.volume);
  EXPECT_TRUE(r.header.compressed);
  EXPECT_EQ(r.header.scalar_type, "uint16");
}

TEST(Nrrd, DetachedHeaderWithByteSkipAndRelativeDataFile) {
  testing::ScratchDir dir;
  write_file(dir / "hdr" / "scan.nhdr", known_header("raw", "LPS", "byte skip: 6\ndata file: ../data/scan.raw\n"));
  write_file(dir / "data" / "scan.raw", "HEADER" + encode<std::int16_t>(known_voxels()));
  // A data file outside the header's folder is read only when the option allows it (docs/security.md).
  ReadOptions outside;
  outside.allow_data_outside_header_folder = true;
  ReadResult r = read_nrrd(dir / "hdr" / "scan.nhdr", outside);
  expect_known_voxels(r.volume);
  EXPECT_EQ(r.header.files.at(0), dir / "hdr" / "../data/scan.raw");
  // byte skip -1: the data are the last bytes of the file.
  write_file(dir / "hdr" / "end.nhdr", known_header("raw", "LPS", "byte skip: -1\ndata file: ../data/scan.raw\n"));
  expect_known_voxels(read_nrrd(dir / "hdr" / "end.nhdr", outside).volume);
  write_file(dir / "hdr" / "data" / "scan.raw", "HEADER" + encode<std::int16_t>(known_voxels()));
  write_file(dir / "hdr" / "in.nhdr", known_header("raw", "LPS", "byte skip: 6\ndata file: data/scan.raw\n"));
  expect_known_voxels(read_nrrd(dir / "hdr" / "in.nhdr").volume);
}

TEST(Nrrd, LineSkipAndSpaceUnits) {
  testing::ScratchDir dir;
  // Space units in cm: directions and origin are converted to mm.
  std::string h =
      "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 4 3 2\n"
      "space directions: (0,0.05,0) (-0.075,0,0) (0,0,0.2)\nspace units: \"cm\" \"cm\" \"cm\"\n"
      "space origin: (1,-2,3)\nendian: little\nencoding: raw\nline skip: 2\ndata file: l.raw\n";
  write_file(dir / "l.nhdr", h);
  write_file(dir / "l.raw", "first line\nsecond\n" + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_nrrd(dir / "l.nhdr");
  expect_known_voxels(r.volume);
  expect_geometry_near(r.volume.geometry, known_geometry(), 1e-12);
  write_file(dir / "short.raw", "only one line\n");
  std::string h2 = h;
  h2.replace(h2.find("l.raw"), 5, "short.raw");
  write_file(dir / "s.nhdr", h2);
  expect_error<InvalidInputError>([&] { read_nrrd(dir / "s.nhdr"); }, {"s.nhdr", "line skip is 2", "only 1 lines"});
}

TEST(Nrrd, GzipByteSkipCountsDecompressedBytes) {
  testing::ScratchDir dir;
  write_file(dir / "c.nhdr", known_header("gz", "LPS", "byte skip: 3\ndata file: c.raw.gz\n"));
  write_file(dir / "c.raw.gz", compress("xyz" + encode<std::int16_t>(known_voxels())));
  expect_known_voxels(read_nrrd(dir / "c.nhdr").volume);
}

TEST(Nrrd, RasSpaceIsFlippedToLps) {
  testing::ScratchDir dir;
  // The same physical volume written in RAS: x and y of every direction and of the origin negated.
  std::string h =
      "NRRD0005\ntype: int16\ndimension: 3\nspace: right-anterior-superior\nsizes: 4 3 2\n"
      "space directions: (0,-0.5,0) (0.75,0,0) (0,0,2)\nendian: little\nencoding: raw\n"
      "space origin: (-10,20,30)\n\n";
  write_file(dir / "ras.nrrd", h + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_nrrd(dir / "ras.nrrd");
  expect_geometry_near(r.volume.geometry, known_geometry());
  expect_known_voxels(r.volume);
}

TEST(Nrrd, MissingSpaceAssumesLpsWithWarningAndUsesSpacings) {
  testing::ScratchDir dir;
  std::string h =
      "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nspacings: 0.5 0.75 2\nendian: little\n"
      "encoding: raw\n\n";
  write_file(dir / "s.nrrd", h + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_nrrd(dir / "s.nrrd");
  EXPECT_EQ(r.volume.geometry.spacing, glm::dvec3(0.5, 0.75, 2));
  EXPECT_EQ(r.volume.geometry.direction, glm::dmat3(1.0));
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_THAT(r.warnings[0], HasSubstr("assumed left-posterior-superior"));
}

TEST(Nrrd, HeaderReadDoesNotNeedVoxels) {
  testing::ScratchDir dir;
  // A header declaring a thesis-size volume over a data file we never create: the header alone answers.
  write_file(dir / "big.nhdr",
             "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 1024 1024 1125\n"
             "space directions: (0.098,0,0) (0,0.098,0) (0,0,0.089)\nendian: little\n"
             "encoding: gzip\ndata file: big.raw.gz\n");
  write_file(dir / "big.raw.gz", compress(std::string(100, '\0')));
  VolumeHeader h = read_nrrd_header(dir / "big.nhdr");
  EXPECT_EQ(h.geometry.dims, (std::array<std::int64_t, 3>{1024, 1024, 1125}));
  EXPECT_TRUE(h.compressed);
  EXPECT_NEAR(h.geometry.spacing.z, 0.089, 1e-12);
}

TEST(Nrrd, FourDimensionalAndTwoDimensionalAreClearErrors) {
  testing::ScratchDir dir;
  write_file(dir / "4d.nrrd", "NRRD0004\ntype: short\ndimension: 4\nsizes: 3 4 3 2\nendian: little\nencoding: raw\n\n");
  expect_error<InvalidInputError>([&] { read_nrrd(dir / "4d.nrrd"); }, {"4d.nrrd", "dimension is 4", "3-D"});
  write_file(dir / "2d.nrrd", "NRRD0004\ntype: short\ndimension: 2\nsizes: 4 3\nendian: little\nencoding: raw\n\n");
  expect_error<InvalidInputError>([&] { read_nrrd(dir / "2d.nrrd"); }, {"2d.nrrd", "dimension is 2"});
}

TEST(Nrrd, UnsupportedEncodingAndTypeAreNamed) {
  testing::ScratchDir dir;
  write_file(dir / "a.nrrd", known_header("ascii") + "\n1 2 3");
  expect_error<InvalidInputError>([&] { read_nrrd(dir / "a.nrrd"); }, {"a.nrrd", "encoding is \"ascii\""});
  std::string h = known_header("raw");
  h.replace(h.find("type: short"), 11, "type: int64");
  write_file(dir / "t.nrrd", h + "\n");
  expect_error<InvalidInputError>([&] { read_nrrd(dir / "t.nrrd"); }, {"t.nrrd", "type is \"int64\""});
}

TEST(Nrrd, LongerRawDataIsWarningBelowASliceAndErrorAbove) {
  testing::ScratchDir dir;
  write_file(dir / "pad.nrrd", known_header("raw") + "\n" + encode<std::int16_t>(known_voxels()) + "pad");
  ReadResult r = read_nrrd(dir / "pad.nrrd");
  expect_known_voxels(r.volume);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_THAT(r.warnings[0], HasSubstr("3 bytes after the declared voxel data"));
  write_file(dir / "extra.nrrd",
             known_header("raw") + "\n" + encode<std::int16_t>(known_voxels()) + std::string(24, '\0'));
  expect_error<InvalidInputError>([&] { read_nrrd(dir / "extra.nrrd"); },
                                  {"extra.nrrd", "24 extra bytes", "whole slice"});
}

TEST(NrrdWriter, RoundTripGzipAndRawKeepVoxelsGeometryAndKeys) {
  testing::ScratchDir dir;
  Volume v = known_volume();
  for (bool gzip : {true, false}) {
    NrrdWriteOptions o;
    o.gzip = gzip;
    o.content = "ivorybill test";
    o.key_values = {{"ivorybill_units", "HU"}, {"note", "two\nlines \\ backslash"}};
    auto path = dir / (gzip ? "v_gz.nrrd" : "v_raw.nrrd");
    write_nrrd(path, v, o);
    ReadResult r = read_nrrd(path);
    EXPECT_EQ(r.volume.voxels, v.voxels);
    expect_geometry_near(r.volume.geometry, v.geometry, 1e-12);
    EXPECT_EQ(r.header.compressed, gzip);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings[0];
    NrrdHeader h = parse_nrrd_header(path);
    EXPECT_EQ(h.space, "left-posterior-superior");
    EXPECT_EQ(h.content, "ivorybill test");
    EXPECT_EQ(h.key_values, o.key_values);
  }
  // No temporary file is left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 2);
}

TEST(NrrdWriter, LabelMapRoundTripThroughReadLabelMap) {
  testing::ScratchDir dir;
  LabelMap labels;
  labels.geometry = known_geometry();
  for (int n = 0; n < 24; ++n) labels.voxels.push_back(static_cast<std::uint8_t>(n * 10));
  write_nrrd(dir / "labels.nrrd", labels);
  LabelMap back = read_label_map(dir / "labels.nrrd");
  EXPECT_EQ(back.voxels, labels.voxels);
  expect_geometry_near(back.geometry, labels.geometry, 1e-12);
  // A CT volume is not a label map.
  write_nrrd(dir / "ct.nrrd", known_volume());
  expect_error<InvalidInputError>([&] { read_label_map(dir / "ct.nrrd"); }, {"ct.nrrd", "type is \"short\"", "uchar"});
}

TEST(NrrdWriter, LargeVolumeStreamsInChunks) {
  testing::ScratchDir dir;
  Volume v;
  v.geometry.dims = {256, 256, 40};  // 5.2 MB of int16: more than one 4 MiB write chunk
  v.voxels.resize(256 * 256 * 40);
  for (std::size_t n = 0; n < v.voxels.size(); ++n) v.voxels[n] = static_cast<std::int16_t>((n * 7919) % 4000 - 1000);
  write_nrrd(dir / "big.nrrd", v);
  std::vector<double> reports;
  ReadResult r = read_nrrd(dir / "big.nrrd", {}, [&](std::string_view task, double f) {
    EXPECT_EQ(task, "read big.nrrd");
    reports.push_back(f);
    return true;
  });
  EXPECT_EQ(r.volume.voxels, v.voxels);
  // Whole-buffer inflation (libdeflate) reports its start and its end.
  ASSERT_GE(reports.size(), 2u);
  EXPECT_EQ(reports.front(), 0.0);
  EXPECT_EQ(reports.back(), 1.0);
}

TEST(NrrdWriter, BadKeyIsConfigError) {
  testing::ScratchDir dir;
  NrrdWriteOptions o;
  o.key_values = {{"a:=b", "c"}};
  expect_error<ConfigError>([&] { write_nrrd(dir / "x.nrrd", known_volume(), o); }, {"a:=b"});
  EXPECT_FALSE(std::filesystem::exists(dir / "x.nrrd"));
}

TEST(Nrrd, CancelFromProgressStopsTheRead) {
  testing::ScratchDir dir;
  write_nrrd(dir / "v.nrrd", known_volume());
  EXPECT_THROW(read_nrrd(dir / "v.nrrd", {}, [](std::string_view, double) { return false; }), CancelledError);
}

}  // namespace
}  // namespace ivorybill::io
