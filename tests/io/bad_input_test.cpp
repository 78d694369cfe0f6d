// Bad input, one test each, across the readers: every case must end in a clear exception that names the
// file and the offending field, value and limit — never a crash, a hang or a silently wrong volume.
#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "io/metaimage.h"
#include "io/nifti.h"
#include "io/nrrd.h"
#include "io/nrrd_writer.h"
#include "io/raw_sidecar.h"
#include "io/volume_reader.h"
#include "io/vti.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

std::string nrrd_header(const std::string& type, const std::string& sizes, const std::string& encoding) {
  return "NRRD0004\ntype: " + type + "\ndimension: 3\nspace: LPS\nsizes: " + sizes +
         "\nspace directions: (1,0,0) (0,1,0) (0,0,1)\nendian: little\nencoding: " + encoding + "\n\n";
}

std::string mha_header(const std::string& extra, const std::string& dims = "4 3 2",
                       const std::string& type = "MET_SHORT") {
  return "ObjectType = Image\nNDims = 3\n" + extra + "DimSize = " + dims + "\nElementType = " + type +
         "\nElementDataFile = LOCAL\n";
}

std::string nifti_header(std::int16_t datatype, std::int16_t bitpix, std::int16_t nx = 4) {
  std::string h(352, '\0');
  std::int32_t s = 348;
  std::memcpy(h.data(), &s, 4);
  std::int16_t dim[8] = {3, nx, 3, 2, 1, 1, 1, 1};
  std::memcpy(h.data() + 40, dim, 16);
  std::memcpy(h.data() + 70, &datatype, 2);
  std::memcpy(h.data() + 72, &bitpix, 2);
  float pixdim[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  std::memcpy(h.data() + 76, pixdim, 32);
  float vox_offset = 352;
  std::memcpy(h.data() + 108, &vox_offset, 4);
  std::memcpy(h.data() + 344, "n+1\0", 4);
  return h;
}

const char* sidecar = R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "scalar_type": "int16"})";

TEST(BadInput, ZeroByteFiles) {
  testing::ScratchDir dir;
  for (const char* name : {"z.nrrd", "z.mha", "z.nii", "z.vti", "z.raw"}) {
    SCOPED_TRACE(name);
    write_file(dir / name, "");
    if (std::string(name) == "z.raw") write_file(dir / "z.raw.json", sidecar);
    expect_error<InvalidInputError>([&] { read_volume(dir / name); }, {name, "empty (0 bytes)"});
  }
}

TEST(BadInput, WrongMagic) {
  testing::ScratchDir dir;
  write_file(dir / "w.nrrd", "NRRX0004\ntype: short\n\n");
  expect_error<InvalidInputError>([&] { read_volume(dir / "w.nrrd"); },
                                  {"w.nrrd", "wrong magic", "NRRX0004", "NRRD0001"});
  write_file(dir / "w.mha", "Hello = World\n");
  expect_error<InvalidInputError>([&] { read_volume(dir / "w.mha"); }, {"w.mha", "wrong magic", "Hello"});
  std::string nii = nifti_header(4, 16);
  nii.replace(344, 4, std::string("xyz\0", 4));
  write_file(dir / "w.nii", nii);
  expect_error<InvalidInputError>([&] { read_volume(dir / "w.nii"); }, {"w.nii", "wrong magic", "xyz", "n+1"});
  std::string small = nifti_header(4, 16);
  std::int32_t s = 1234;
  std::memcpy(small.data(), &s, 4);
  write_file(dir / "s.nii", small);
  expect_error<InvalidInputError>([&] { read_volume(dir / "s.nii"); }, {"s.nii", "sizeof_hdr is 1234", "348"});
  write_file(dir / "w.vti", "\x89PNG\r\n\x1a\n binary");
  expect_error<InvalidInputError>([&] { read_volume(dir / "w.vti"); }, {"w.vti", "wrong magic", "VTKFile"});
}

TEST(BadInput, BinaryWhereAHeaderLineShouldBe) {
  testing::ScratchDir dir;
  write_file(dir / "b.nrrd", "NRRD0004\ntype: short\n" + std::string(100000, 'x'));
  expect_error<InvalidInputError>([&] { read_volume(dir / "b.nrrd"); }, {"b.nrrd", "header line longer than 65536"});
}

TEST(BadInput, TruncatedFiles) {
  testing::ScratchDir dir;
  const std::string voxels = encode<std::int16_t>(known_voxels());  // 48 bytes
  const std::string cut = voxels.substr(0, 30);
  write_file(dir / "t.nrrd", nrrd_header("short", "4 3 2", "raw") + cut);
  expect_error<InvalidInputError>([&] { read_volume(dir / "t.nrrd"); },
                                  {"t.nrrd", "truncated", "48 bytes", "holds 30"});
  write_file(dir / "t.mha", mha_header("") + cut);
  expect_error<InvalidInputError>([&] { read_volume(dir / "t.mha"); }, {"t.mha", "truncated", "48 bytes", "holds 30"});
  write_file(dir / "t.nii", nifti_header(4, 16) + cut);
  expect_error<InvalidInputError>([&] { read_volume(dir / "t.nii"); }, {"t.nii", "truncated", "48 bytes", "holds 30"});
  write_file(dir / "h.nii", nifti_header(4, 16).substr(0, 200));
  expect_error<InvalidInputError>([&] { read_volume(dir / "h.nii"); }, {"h.nii", "truncated", "348 bytes", "only 200"});
  write_file(dir / "t.raw", cut);
  write_file(dir / "t.raw.json", sidecar);
  expect_error<InvalidInputError>([&] { read_volume(dir / "t.raw"); }, {"t.raw", "truncated", "48 bytes", "holds 30"});
  // A header that stops before its blank line.
  write_file(dir / "h.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\n");
  expect_error<InvalidInputError>([&] { read_volume(dir / "h.nrrd"); }, {"h.nrrd", "ends inside the header"});
  write_file(dir / "h.mha", "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\n");
  expect_error<InvalidInputError>([&] { read_volume(dir / "h.mha"); }, {"h.mha", "no ElementDataFile"});
}

TEST(BadInput, TruncatedAndCorruptGzipStreams) {
  testing::ScratchDir dir;
  const std::string gz = compress(encode<std::int16_t>(known_voxels()));
  write_file(dir / "t.nrrd", nrrd_header("short", "4 3 2", "gzip") + gz.substr(0, gz.size() / 2));
  expect_error<InvalidInputError>([&] { read_volume(dir / "t.nrrd"); }, {"t.nrrd", "truncated", "48 bytes"});
  write_file(dir / "t.nii.gz", compress(nifti_header(4, 16) + encode<std::int16_t>(known_voxels())).substr(0, 60));
  expect_error<InvalidInputError>([&] { read_volume(dir / "t.nii.gz"); }, {"t.nii.gz", "truncated"});
  std::string corrupt = gz;
  for (std::size_t n = 12; n < corrupt.size() - 8; ++n) corrupt[n] = static_cast<char>(0xff);
  write_file(dir / "c.nrrd", nrrd_header("short", "4 3 2", "gzip") + corrupt);
  expect_error<InvalidInputError>([&] { read_volume(dir / "c.nrrd"); }, {"c.nrrd", "corrupt"});
}

TEST(BadInput, GzipThatInflatesPastItsDeclaredSize) {
  testing::ScratchDir dir;
  // 10 MB of zeros compress to ~10 kB; declared as 24 voxels, the read must stop at the first extra byte.
  const std::string bomb = compress(std::string(10'000'000, '\0'));
  write_file(dir / "b.nrrd", nrrd_header("short", "4 3 2", "gzip") + bomb);
  expect_error<InvalidInputError>([&] { read_volume(dir / "b.nrrd"); },
                                  {"b.nrrd", "inflates past its declared size", "48 bytes", "sizes 4 3 2"});
  write_file(dir / "b.mha",
             mha_header("CompressedData = True\n") + compress(std::string(1000, '\0'), DeflateWriter::Wrapper::zlib));
  expect_error<InvalidInputError>([&] { read_volume(dir / "b.mha"); },
                                  {"b.mha", "inflates past its declared size", "48"});
  write_file(dir / "b.nii.gz", compress(nifti_header(4, 16) + std::string(1000, '\0')));
  expect_error<InvalidInputError>([&] { read_volume(dir / "b.nii.gz"); },
                                  {"b.nii.gz", "inflates past its declared size", "400 bytes"});
}

TEST(BadInput, DimensionsWhoseProductOverflowsOrExceedsMemory) {
  testing::ScratchDir dir;
  write_file(dir / "o.nrrd", nrrd_header("short", "4294967296 4294967296 4", "raw"));
  expect_error<InvalidInputError>([&] { read_volume(dir / "o.nrrd"); },
                                  {"o.nrrd", "sizes axis 0 is 4294967296", "65536"});
  write_file(dir / "n.nrrd", nrrd_header("short", "4 -3 2", "raw"));
  expect_error<InvalidInputError>([&] { read_volume(dir / "n.nrrd"); }, {"n.nrrd", "sizes axis 1 is -3"});
  write_file(dir / "o.mha", mha_header("", "100000 2 2"));
  expect_error<InvalidInputError>([&] { read_volume(dir / "o.mha"); }, {"o.mha", "DimSize axis 0 is 100000"});
  write_file(dir / "o.raw", "");
  write_file(dir / "o.raw.json", R"({"dims": [70000, 1, 1], "spacing": [1, 1, 1], "scalar_type": "int16"})");
  expect_error<InvalidInputError>([&] { read_volume(dir / "o.raw"); }, {"o.raw.json", "dims axis 0 is 70000"});
  write_file(dir / "o.nii", nifti_header(4, 16, -4));
  expect_error<InvalidInputError>([&] { read_volume(dir / "o.nii"); }, {"o.nii", "dim axis 0 is -4"});

  // 65536³ int16 = 563 TB: no machine has it. The header alone triggers the memory error, before any
  // allocation and without a file of that size (byte skip -1 would need the data; gzip does not).
  write_file(dir / "m.nrrd", nrrd_header("short", "65536 65536 65536", "gzip") + compress("x"));
  expect_error<ResourceError>([&] { read_volume(dir / "m.nrrd"); }, {"m.nrrd", "needs 563 TB"});
  // The same with an explicit limit on a volume that is small but not small enough.
  write_file(dir / "l.nrrd", nrrd_header("short", "64 64 64", "raw") + std::string(64 * 64 * 64 * 2, '\0'));
  ReadOptions o;
  o.memory_limit_bytes = 100'000;
  expect_error<ResourceError>([&] { read_volume(dir / "l.nrrd", o); }, {"l.nrrd", "needs 1.05 MB", "only 100 kB"});
}

TEST(BadInput, NanAndInfVoxels) {
  testing::ScratchDir dir;
  std::vector<float> v(24, 1.0f);
  v[5] = std::numeric_limits<float>::quiet_NaN();
  write_file(dir / "nan.nrrd", nrrd_header("float", "4 3 2", "raw") + encode<float>(v));
  expect_error<InvalidInputError>([&] { read_volume(dir / "nan.nrrd"); }, {"nan.nrrd", "voxel 5 is nan", "finite"});
  v[5] = 1.0f;
  v[17] = -std::numeric_limits<float>::infinity();
  write_file(dir / "inf.nii", nifti_header(16, 32) + encode<float>(v));
  expect_error<InvalidInputError>([&] { read_volume(dir / "inf.nii"); }, {"inf.nii", "voxel 17 is -inf"});
  v[17] = 1e6f;
  write_file(dir / "big.mha", mha_header("", "4 3 2", "MET_FLOAT") + encode<float>(v));
  expect_error<InvalidInputError>([&] { read_volume(dir / "big.mha"); }, {"big.mha", "voxel 17", "1000000", "32767"});
}

TEST(BadInput, MalformedFieldsNameFieldAndValue) {
  testing::ScratchDir dir;
  std::string h = nrrd_header("short", "4 3 2", "raw");
  h.replace(h.find("(1,0,0)"), 7, "(1,0,x)");
  write_file(dir / "d.nrrd", h + std::string(48, '\0'));
  expect_error<InvalidInputError>([&] { read_volume(dir / "d.nrrd"); }, {"d.nrrd", "space directions", "\"x\""});
  h = nrrd_header("short", "4 3 2", "raw");
  h.replace(h.find("(1,0,0)"), 7, "(0,0,0)");
  write_file(dir / "z.nrrd", h + std::string(48, '\0'));
  expect_error<InvalidInputError>([&] { read_volume(dir / "z.nrrd"); }, {"z.nrrd", "space directions axis 0"});
  h = nrrd_header("short", "4 3 2", "raw");
  h.replace(h.find("endian: little"), 14, "endian: middle");
  write_file(dir / "e.nrrd", h + std::string(48, '\0'));
  expect_error<InvalidInputError>([&] { read_volume(dir / "e.nrrd"); }, {"e.nrrd", "endian is \"middle\""});
  write_file(dir / "s.mha", mha_header("ElementSpacing = 1 0 1\n") + std::string(48, '\0'));
  expect_error<InvalidInputError>([&] { read_volume(dir / "s.mha"); }, {"s.mha", "spacing along axis 1 is 0"});
  std::string nii = nifti_header(4, 16);
  float bad_offset = 100;
  std::memcpy(nii.data() + 108, &bad_offset, 4);
  write_file(dir / "v.nii", nii + std::string(48, '\0'));
  expect_error<InvalidInputError>([&] { read_volume(dir / "v.nii"); }, {"v.nii", "vox_offset is 100", "352"});
}

TEST(BadInput, DetachedDataFileMissing) {
  testing::ScratchDir dir;
  write_file(dir / "d.nhdr",
             "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nendian: little\nencoding: raw\n"
             "data file: gone.raw\n");
  expect_error<IOError>([&] { read_volume_header(dir / "d.nhdr"); }, {"gone.raw", "does not exist"});
}

// Detached data files stay in the header's folder (symlinks followed) unless the load option allows more.
// Each fixture has a data file of the right size outside, so only the folder rule stops the read.
TEST(BadInput, DetachedDataFileOutsideTheHeadersFolderIsRefused) {
  testing::ScratchDir dir;
  const std::string voxels = encode<std::int16_t>(known_voxels());
  std::filesystem::create_directories(dir / "in/sub");
  std::filesystem::create_directories(dir / "other");
  write_file(dir / "outside.raw", voxels);
  write_file(dir / "other/abs.raw", voxels);
  std::filesystem::create_symlink(dir / "outside.raw", dir / "in/link.raw");
  std::filesystem::create_directory_symlink(dir / "other", dir / "in/linkdir");
  const std::string nhdr =
      "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 4 3 2\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
      "endian: little\nencoding: raw\ndata file: ";
  const std::string mhd = "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_SHORT\nElementDataFile = ";
  const std::string abs = (dir / "other/abs.raw").string();
  struct Case {
    std::string header, field, value;
  };
  const std::vector<Case> cases = {
      {"up.nhdr", "data file", "../outside.raw"},         {"abs.nhdr", "data file", abs},
      {"etc.nhdr", "data file", "/etc/passwd"},           {"link.nhdr", "data file", "link.raw"},
      {"up.mhd", "ElementDataFile", "../outside.raw"},    {"deep.mhd", "ElementDataFile", "sub/../../outside.raw"},
      {"link.mhd", "ElementDataFile", "linkdir/abs.raw"}, {"abs.mhd", "ElementDataFile", abs},
      {"etc.mhd", "ElementDataFile", "/etc/passwd"},
  };
  const std::string folder = std::filesystem::canonical(dir / "in").string();
  for (const Case& c : cases) {
    SCOPED_TRACE(c.header);
    const bool nrrd = c.header.ends_with(".nhdr");
    write_file(dir / "in" / c.header, (nrrd ? nhdr : mhd) + c.value + "\n");
    const std::string field_value = c.field + " is \"" + c.value + "\"";
    expect_error<InvalidInputError>(
        [&] { read_volume_header(dir / "in" / c.header); },
        {c.header, field_value, "outside the header's folder " + folder, "allow_data_outside_header_folder"});
    expect_error<InvalidInputError>([&] { read_volume(dir / "in" / c.header); }, {c.header, field_value});
    if (c.value == "/etc/passwd") continue;
    // The documented option lets a trusted header read it; the voxels are the ones outside.
    ReadOptions allow;
    allow.allow_data_outside_header_folder = true;
    expect_known_voxels(read_volume(dir / "in" / c.header, allow).volume);
  }
  // Inside the folder, also below it and through a symlink that stays inside, is read as before.
  write_file(dir / "in/sub/data.raw", voxels);
  std::filesystem::create_symlink("sub/data.raw", dir / "in/near.raw");
  write_file(dir / "in/ok.nhdr", nhdr + "sub/data.raw\n");
  write_file(dir / "in/ok.mhd", mhd + "near.raw\n");
  expect_known_voxels(read_volume(dir / "in/ok.nhdr").volume);
  expect_known_voxels(read_volume(dir / "in/ok.mhd").volume);
}

// Junk after a gzip stream is an error; another gzip member after it is data, as gzip defines.
TEST(BadInput, JunkAfterTheGzipStreamIsRefused) {
  testing::ScratchDir dir;
  const std::string voxels = encode<std::int16_t>(known_voxels());
  const std::string junk(5000, '\x42');
  write_file(dir / "j.nrrd", nrrd_header("short", "4 3 2", "gzip") + compress(voxels) + junk);
  expect_error<InvalidInputError>([&] { read_volume(dir / "j.nrrd"); },
                                  {"j.nrrd", "5000 bytes follow the end of the compressed data", "sizes 4 3 2"});
  // 8-bit voxels take the streamed path (whole-buffer inflation is for 16-bit ones): refused the same.
  std::string bytes;
  for (std::int16_t v : known_voxels()) bytes += static_cast<char>(v & 0x7f);
  write_file(dir / "u8.nrrd", nrrd_header("uchar", "4 3 2", "gzip") + compress(bytes) + junk);
  expect_error<InvalidInputError>([&] { read_volume(dir / "u8.nrrd"); },
                                  {"u8.nrrd", "5000 bytes follow the end of the compressed data"});
  write_file(dir / "j.nii.gz", compress(nifti_header(4, 16) + voxels) + junk);
  expect_error<InvalidInputError>([&] { read_volume(dir / "j.nii.gz"); }, {"j.nii.gz", "5000 bytes follow"});
  write_file(dir / "j.mha",
             mha_header("CompressedData = True\n") + compress(voxels, DeflateWriter::Wrapper::zlib) + junk);
  expect_error<InvalidInputError>([&] { read_volume(dir / "j.mha"); }, {"j.mha", "5000 bytes follow"});
  // Two members (`cat a.gz b.gz`) are one stream.
  write_file(dir / "two.nrrd",
             nrrd_header("short", "4 3 2", "gzip") + compress(voxels.substr(0, 20)) + compress(voxels.substr(20)));
  expect_known_voxels(read_volume(dir / "two.nrrd").volume);
}

// scl_slope: 0 and NaN are no scaling (NaN with a warning naming it, as nibabel writes it); infinity, or
// a slope with an intercept that is not a number, is an error naming the field and the value.
TEST(BadInput, NiftiSlopeThatIsNotANumber) {
  testing::ScratchDir dir;
  auto nifti = [&](float slope, float inter) {
    std::string h = nifti_header(16, 32);  // float32
    std::memcpy(h.data() + 112, &slope, 4);
    std::memcpy(h.data() + 116, &inter, 4);
    std::vector<float> v;
    for (std::int16_t x : known_voxels()) v.push_back(static_cast<float>(x));
    return h + encode<float>(v);
  };
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  write_file(dir / "nan.nii", nifti(nan, nan));
  ReadResult r = read_volume(dir / "nan.nii");
  EXPECT_EQ(r.header.rescale_slope, 1.0);
  EXPECT_EQ(r.header.rescale_intercept, 0.0);
  EXPECT_EQ(r.volume.at(3, 2, 1), known_value(3, 2, 1));
  EXPECT_THAT(r.warnings, ::testing::Contains(HasSubstr("nan.nii: scl_slope is NaN; read as no scaling")));
  write_file(dir / "inf.nii", nifti(inf, 0));
  expect_error<InvalidInputError>([&] { read_volume(dir / "inf.nii"); }, {"inf.nii", "scl_slope is inf", "finite"});
  write_file(dir / "ninf.nii", nifti(-inf, 0));
  expect_error<InvalidInputError>([&] { read_volume_header(dir / "ninf.nii"); }, {"ninf.nii", "scl_slope is -inf"});
  write_file(dir / "inter.nii", nifti(2, nan));
  expect_error<InvalidInputError>([&] { read_volume(dir / "inter.nii"); },
                                  {"inter.nii", "scl_slope is 2 but scl_inter is nan"});
  // A real slope still applies: HU = 2 × value + 10.
  write_file(dir / "two.nii", nifti(2, 10));
  EXPECT_EQ(read_volume(dir / "two.nii").volume.at(1, 1, 1), 2 * known_value(1, 1, 1) + 10);
}

}  // namespace
}  // namespace ivorybill::io
