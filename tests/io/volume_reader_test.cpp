#include "io/volume_reader.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/memory.h"
#include "io/nrrd_writer.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

// The known volume in each single-file format this module reads, all describing the same voxels and
// the same physical geometry (mm, LPS).
void write_known_in_every_format(const testing::ScratchDir& dir) {
  write_nrrd(dir / "k.nrrd", known_volume());
  const std::string voxels = encode<std::int16_t>(known_voxels());
  write_file(dir / "k.mha",
             "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
             "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 10 -20 30\nElementSpacing = 0.5 0.75 2\n"
             "DimSize = 4 3 2\nElementType = MET_SHORT\nElementDataFile = LOCAL\n" +
                 voxels);
  write_file(dir / "k.raw", voxels);
  write_file(dir / "k.raw.json", R"({"dims": [4, 3, 2], "spacing": [0.5, 0.75, 2], "origin": [10, -20, 30],
                                     "direction": [0, 1, 0, -1, 0, 0, 0, 0, 1], "scalar_type": "int16"})");
  std::string values;
  for (auto v : known_voxels()) values += std::to_string(v) + " ";
  write_file(dir / "k.vti",
             "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
             "<ImageData WholeExtent=\"0 3 0 2 0 1\" Origin=\"10 -20 30\" Spacing=\"0.5 0.75 2\" "
             "Direction=\"0 -1 0 1 0 0 0 0 1\">\n<Piece Extent=\"0 3 0 2 0 1\">\n<PointData>\n"
             "<DataArray type=\"Int16\" Name=\"ct\" format=\"ascii\">" +
                 values + "</DataArray>\n</PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n");
  // NIfTI: sform rows in RAS (x and y of the LPS geometry negated).
  std::string nii(352, '\0');
  auto put_i16 = [&](std::size_t o, std::int16_t v) { std::memcpy(nii.data() + o, &v, 2); };
  auto put_f32 = [&](std::size_t o, float v) { std::memcpy(nii.data() + o, &v, 4); };
  std::int32_t sizeof_hdr = 348;
  std::memcpy(nii.data(), &sizeof_hdr, 4);
  std::int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  for (int n = 0; n < 8; ++n) put_i16(40 + 2 * n, dim[n]);
  put_i16(70, 4);
  put_i16(72, 16);
  float pixdim[8] = {1, 0.5f, 0.75f, 2, 1, 1, 1, 1};
  for (int n = 0; n < 8; ++n) put_f32(76 + 4 * n, pixdim[n]);
  put_f32(108, 352);
  nii[123] = 2;
  put_i16(254, 1);
  const float rows[3][4] = {{0, 0.75f, 0, -10}, {-0.5f, 0, 0, 20}, {0, 0, 2, 30}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put_f32(280 + 16 * r + 4 * c, rows[r][c]);
  std::memcpy(nii.data() + 344, "n+1\0", 4);
  write_file(dir / "k.nii", nii + voxels);
  write_file(dir / "k.nii.gz", compress(nii + voxels));
}

TEST(VolumeReader, FormatNamesRoundTripAndTyposAreSuggested) {
  for (auto f : {VolumeFormat::automatic, VolumeFormat::nrrd, VolumeFormat::metaimage, VolumeFormat::nifti,
                 VolumeFormat::vti, VolumeFormat::dicom, VolumeFormat::tiff, VolumeFormat::raw})
    EXPECT_EQ(parse_volume_format(to_string(f)), f);
  expect_error<ConfigError>([] { parse_volume_format("nifty"); }, {"\"nifty\"", "did you mean \"nifti\""});
}

TEST(VolumeReader, DetectsFormatsByExtensionFolderAndPattern) {
  testing::ScratchDir dir;
  write_known_in_every_format(dir);
  EXPECT_EQ(detect_volume_format(dir / "k.nrrd"), VolumeFormat::nrrd);
  EXPECT_EQ(detect_volume_format(dir / "k.mha"), VolumeFormat::metaimage);
  EXPECT_EQ(detect_volume_format(dir / "k.nii"), VolumeFormat::nifti);
  EXPECT_EQ(detect_volume_format(dir / "k.nii.gz"), VolumeFormat::nifti);
  EXPECT_EQ(detect_volume_format(dir / "k.vti"), VolumeFormat::vti);
  EXPECT_EQ(detect_volume_format(dir / "k.raw"), VolumeFormat::raw);
  write_file(dir / "hdr.nhdr", "NRRD0004\n");
  EXPECT_EQ(detect_volume_format(dir / "hdr.nhdr"), VolumeFormat::nrrd);
  // Unknown extension: recognised by the magic.
  std::filesystem::copy_file(dir / "k.nrrd", dir / "k.dat");
  EXPECT_EQ(detect_volume_format(dir / "k.dat"), VolumeFormat::nrrd);

  std::string dicom(200, '\0');
  dicom.replace(128, 4, "DICM");
  write_file(dir / "dcm" / "IM0001", dicom);
  write_file(dir / "dcm" / "readme.txt", "not dicom");
  EXPECT_EQ(detect_volume_format(dir / "dcm"), VolumeFormat::dicom);
  write_file(dir / "tif" / "slice_0001.tif", "II*\0");
  EXPECT_EQ(detect_volume_format(dir / "tif"), VolumeFormat::tiff);
  EXPECT_EQ(detect_volume_format(dir / "tif" / "slice_%04d.tif"), VolumeFormat::tiff);

  write_file(dir / "lone.raw", "1234");
  expect_error<InvalidInputError>([&] { detect_volume_format(dir / "lone.raw"); },
                                  {"lone.raw", "JSON sidecar", "lone.json"});
  expect_error<IOError>([&] { detect_volume_format(dir / "absent.nrrd"); }, {"absent.nrrd", "does not exist"});
  std::filesystem::create_directories(dir / "empty");
  expect_error<InvalidInputError>([&] { detect_volume_format(dir / "empty"); }, {"empty", "neither DICOM"});
  write_file(dir / "notes.txt", "hello");
  expect_error<InvalidInputError>([&] { detect_volume_format(dir / "notes.txt"); }, {"notes.txt", "cannot tell"});
}

TEST(VolumeReader, EveryFormatGivesTheSameVolume) {
  testing::ScratchDir dir;
  write_known_in_every_format(dir);
  for (const char* name : {"k.nrrd", "k.mha", "k.nii", "k.nii.gz", "k.vti", "k.raw"}) {
    SCOPED_TRACE(name);
    ReadResult r = read_volume(dir / name);
    expect_known_voxels(r.volume);
    expect_geometry_near(r.volume.geometry, known_geometry(), 1e-6);
    VolumeHeader h = read_volume_header(dir / name);
    EXPECT_EQ(h.format, r.header.format);
    expect_geometry_near(h.geometry, r.volume.geometry, 0);
    EXPECT_EQ(h.scalar_type, "int16");
  }
}

TEST(VolumeReader, FormatOptionAndSpacingOption) {
  testing::ScratchDir dir;
  write_nrrd(dir / "scan.dat", known_volume(), {});
  ReadOptions o;
  o.format = VolumeFormat::nrrd;
  o.spacing = glm::dvec3(1, 2, 3);
  ReadResult r = read_volume(dir / "scan.dat", o);
  EXPECT_EQ(r.volume.geometry.spacing, glm::dvec3(1, 2, 3));
  o.format = VolumeFormat::metaimage;
  expect_error<InvalidInputError>([&] { read_volume(dir / "scan.dat", o); }, {"scan.dat", "wrong magic"});
}

// `ivorybill plan` reads headers of thesis-size volumes: they must answer without touching voxel data.
// The data files are sparse, so the test needs no disk space.
TEST(VolumeReader, HeadersOfThesisSizeVolumesAnswerFast) {
  testing::ScratchDir dir;
  const std::uint64_t bytes = 1024ull * 1024 * 1125 * 2;
  write_file(dir / "head.raw", "");
  std::filesystem::resize_file(dir / "head.raw", bytes);
  write_file(dir / "head.raw.json",
             R"({"dims": [1024, 1024, 1125], "spacing": [0.098, 0.098, 0.089], "scalar_type": "int16"})");
  write_file(dir / "head.nhdr",
             "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 1024 1024 1125\n"
             "space directions: (0.098,0,0) (0,0.098,0) (0,0,0.089)\nendian: little\nencoding: raw\n"
             "data file: head.raw\n");
  for (const char* name : {"head.raw", "head.nhdr"}) {
    auto start = std::chrono::steady_clock::now();
    VolumeHeader h = read_volume_header(dir / name);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 1.0) << name;  // a guard: a header read takes milliseconds; reading the 2.4 GB, seconds
    EXPECT_EQ(h.geometry.voxel_count(), 1024ll * 1024 * 1125);
    EXPECT_EQ(h.file_bytes, bytes);
    // Streaming keeps the read's peak near the int16 result (2.36 GB), far from twice it.
    EXPECT_LT(estimate_read_peak_bytes(h), bytes + (32u << 20)) << name;
  }
}

TEST(VolumeReader, PeakEstimates) {
  VolumeHeader h;
  h.geometry.dims = {1024, 1024, 515};
  h.bytes_per_voxel = 2;
  const std::uint64_t result = 1024ull * 1024 * 515 * 2;  // 1.08 GB
  for (auto f : {VolumeFormat::nrrd, VolumeFormat::metaimage, VolumeFormat::nifti, VolumeFormat::raw}) {
    h.format = f;
    h.compressed = false;
    EXPECT_EQ(estimate_read_peak_bytes(h), result + (16u << 20));
    h.compressed = true;
    EXPECT_LT(estimate_read_peak_bytes(h), result + (24u << 20));
  }
  h.format = VolumeFormat::vti;
  h.compressed = false;
  EXPECT_EQ(estimate_read_peak_bytes(h), 2 * result);  // VTK holds the stored array whole
  h.format = VolumeFormat::dicom;
  EXPECT_EQ(estimate_read_peak_bytes(h), result + 2 * 1024 * 1024 * 2);
}

TEST(VolumeReader, MemoryLimitRefusesBeforeAllocating) {
  testing::ScratchDir dir;
  write_known_in_every_format(dir);
  ReadOptions o;
  o.memory_limit_bytes = 40;  // the 24-voxel result alone needs 48 bytes
  for (const char* name : {"k.nrrd", "k.mha", "k.nii", "k.nii.gz", "k.vti", "k.raw"}) {
    SCOPED_TRACE(name);
    expect_error<ResourceError>([&] { read_volume(dir / name, o); }, {name, "needs", "only 40 B"});
  }
}

// The reconstruct pipeline reads the thesis's tucked scan, 1024 × 1024 × 515 int16 (1.08 GB), and must not
// double memory while doing so (a gzip file adds its compressed bytes, mapped while they inflate). Disabled by default
// (it writes 1 GB twice); run alone, since peak RSS is per process: --gtest_also_run_disabled_tests
// --gtest_filter='*ThesisSize*'.
TEST(VolumeReader, DISABLED_ReadsThesisSizeWithoutDoublingMemory) {
  testing::ScratchDir dir;
  const std::uint64_t bytes = 1024ull * 1024 * 515 * 2;
  {
    // Written in slabs so the test itself never holds the volume twice.
    write_file(dir / "tucked.nhdr",
               "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 1024 1024 515\n"
               "space directions: (0.26,0,0) (0,0.26,0) (0,0,0.518)\nendian: little\n"
               "encoding: raw\ndata file: tucked.raw\n");
    std::ofstream out(dir / "tucked.raw", std::ios::binary);
    std::vector<std::int16_t> slice(1024 * 1024);
    for (int k = 0; k < 515; ++k) {
      for (std::size_t n = 0; n < slice.size(); ++n) slice[n] = static_cast<std::int16_t>((n + k) % 3000 - 1000);
      out.write(reinterpret_cast<const char*>(slice.data()), static_cast<std::streamsize>(slice.size() * 2));
    }
  }
  const std::uint64_t before = peak_rss_bytes();
  auto start = std::chrono::steady_clock::now();
  ReadResult r = read_volume(dir / "tucked.nhdr");
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::uint64_t grown = peak_rss_bytes() - before;
  std::printf("read %s in %.2f s, peak RSS grew by %s\n", format_bytes(bytes).c_str(), seconds,
              format_bytes(grown).c_str());
  EXPECT_EQ(r.volume.voxels[1024 * 1024 * 3 + 5], static_cast<std::int16_t>((5 + 3) % 3000 - 1000));
  EXPECT_LT(grown, bytes + (64u << 20));
  // The gzip path, through the writer (which streams too). The read inflates the whole stream into the
  // result with libdeflate, the compressed bytes mapped beside it: the peak may grow by one volume plus
  // the compressed file, no more.
  NrrdWriteOptions o;
  o.gzip_level = 1;
  write_nrrd(dir / "tucked.nrrd", r.volume, o);
  const std::uint64_t compressed = std::filesystem::file_size(dir / "tucked.nrrd");
  r = ReadResult{};
  start = std::chrono::steady_clock::now();
  ReadResult g = read_volume(dir / "tucked.nrrd");
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("gzip: read in %.2f s, peak RSS now %s above the start\n", seconds,
              format_bytes(peak_rss_bytes() - before).c_str());
  EXPECT_EQ(g.volume.voxels[1024 * 1024 * 3 + 5], static_cast<std::int16_t>((5 + 3) % 3000 - 1000));
  EXPECT_LT(peak_rss_bytes() - before, bytes + compressed + (64u << 20));
}

}  // namespace
}  // namespace ivorybill::io
