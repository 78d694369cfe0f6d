#include "io/metaimage.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

// As ITK writes it: TransformMatrix lists the direction of axis i, then j, then k. For the known
// geometry (i toward +P, j toward -L) that is "0 1 0 -1 0 0 0 0 1".
std::string known_mha_header(const std::string& data_file, const std::string& extra = "") {
  return "ObjectType = Image\n"
         "NDims = 3\n"
         "BinaryData = True\n"
         "BinaryDataByteOrderMSB = False\n" +
         extra +
         "TransformMatrix = 0 1 0 -1 0 0 0 0 1\n"
         "Offset = 10 -20 30\n"
         "CenterOfRotation = 0 0 0\n"
         "AnatomicalOrientation = ALI\n"
         "ElementSpacing = 0.5 0.75 2\n"
         "DimSize = 4 3 2\n"
         "ElementType = MET_SHORT\n"
         "ElementDataFile = " +
         data_file + "\n";
}

TEST(MetaImage, LocalRawGivesValuesAndGeometry) {
  testing::ScratchDir dir;
  write_file(dir / "a.mha", known_mha_header("LOCAL") + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_metaimage(dir / "a.mha");
  expect_known_voxels(r.volume);
  expect_geometry_near(r.volume.geometry, known_geometry());
  EXPECT_TRUE(r.warnings.empty()) << r.warnings[0];
}

TEST(MetaImage, DetachedMhdWithBigEndianFloat) {
  testing::ScratchDir dir;
  std::string h = known_mha_header("scan.raw");
  h.replace(h.find("BinaryDataByteOrderMSB = False"), 30, "ElementByteOrderMSB = True");
  h.replace(h.find("MET_SHORT"), 9, "MET_FLOAT");
  write_file(dir / "scan.mhd", h);
  write_file(dir / "scan.raw", encode<float>(known_voxels(), true));
  ReadResult r = read_metaimage(dir / "scan.mhd");
  expect_known_voxels(r.volume);
  EXPECT_EQ(r.header.scalar_type, "float32");
  EXPECT_EQ(r.header.files.at(0), dir / "scan.raw");
}

TEST(MetaImage, CompressedDataWithSize) {
  testing::ScratchDir dir;
  std::string z = compress(encode<std::int16_t>(known_voxels()), DeflateWriter::Wrapper::zlib);
  write_file(
      dir / "z.mha",
      known_mha_header("LOCAL", "CompressedData = True\nCompressedDataSize = " + std::to_string(z.size()) + "\n") + z);
  ReadResult r = read_metaimage(dir / "z.mha");
  expect_known_voxels(r.volume);
  EXPECT_TRUE(r.header.compressed);
}

TEST(MetaImage, OrientationThatContradictsTheMatrixWarns) {
  testing::ScratchDir dir;
  std::string h = known_mha_header("LOCAL");
  h.replace(h.find("AnatomicalOrientation = ALI"), 27, "AnatomicalOrientation = RAI");
  write_file(dir / "o.mha", h + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_metaimage(dir / "o.mha");
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_THAT(r.warnings[0], HasSubstr("AnatomicalOrientation RAI does not match"));
  expect_geometry_near(r.volume.geometry, known_geometry());  // the matrix wins, as in ITK
}

TEST(MetaImage, WrongNDimsTypeAndChannelsAreNamed) {
  testing::ScratchDir dir;
  std::string h = known_mha_header("LOCAL");
  h.replace(h.find("NDims = 3"), 9, "NDims = 4");
  write_file(dir / "n.mha", h);
  expect_error<InvalidInputError>([&] { read_metaimage(dir / "n.mha"); }, {"n.mha", "NDims is 4"});
  h = known_mha_header("LOCAL");
  h.replace(h.find("MET_SHORT"), 9, "MET_LONG_LONG");
  write_file(dir / "t.mha", h);
  expect_error<InvalidInputError>([&] { read_metaimage(dir / "t.mha"); },
                                  {"t.mha", "ElementType is \"MET_LONG_LONG\""});
  write_file(dir / "c.mha", known_mha_header("LOCAL", "ElementNumberOfChannels = 3\n"));
  expect_error<InvalidInputError>([&] { read_metaimage(dir / "c.mha"); }, {"c.mha", "ElementNumberOfChannels is 3"});
}

TEST(MetaImage, MissingDataFileIsIOError) {
  testing::ScratchDir dir;
  write_file(dir / "m.mhd", known_mha_header("absent.raw"));
  expect_error<IOError>([&] { read_metaimage(dir / "m.mhd"); }, {"absent.raw", "does not exist"});
}

TEST(MetaImage, CompressedDataSizeBeyondFileIsTruncated) {
  testing::ScratchDir dir;
  std::string z = compress(encode<std::int16_t>(known_voxels()), DeflateWriter::Wrapper::zlib);
  write_file(dir / "z.mha", known_mha_header("LOCAL", "CompressedData = True\nCompressedDataSize = 100000\n") + z);
  expect_error<InvalidInputError>([&] { read_metaimage_header(dir / "z.mha"); },
                                  {"z.mha", "truncated", "CompressedDataSize is 100000"});
}

}  // namespace
}  // namespace ivorybill::io
