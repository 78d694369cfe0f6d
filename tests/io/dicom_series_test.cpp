#include "io/dicom_series.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gdcmImageChangeTransferSyntax.h>
#include <gdcmImageReader.h>
#include <gdcmImageWriter.h>
#include <gdcmReader.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::io {
namespace {

namespace fs = std::filesystem;
using ivorybill::testing::ScratchDir;

// One CT slice as a DICOM Part 10 file, written with gdcm::Writer from a DataSet filled here, so every tag
// (and every mistake) is under the test's control.
struct SliceSpec {
  std::string series_uid = "1.2.826.0.1.3680043.2.1125.7.1";
  std::string description = "skull";
  std::string modality = "CT";
  glm::dvec3 ipp{0.0};
  glm::dvec3 row_dir{1, 0, 0};  // IOP first triple: direction of increasing column index
  glm::dvec3 col_dir{0, 1, 0};  // IOP second triple: direction of increasing row index
  double row_spacing = 0.5;     // PixelSpacing[0]: between rows
  double col_spacing = 0.25;    // PixelSpacing[1]: between columns
  int rows = 3, cols = 4;
  bool is_signed = false;  // PixelRepresentation
  double slope = 1, intercept = -1024;
  int frames = 1;
  std::vector<std::int32_t> stored;  // rows * cols values, row by row
};

std::string ds_triple(const glm::dvec3& v) { return fmt::format("{}\\{}\\{}", v.x, v.y, v.z); }

void write_dicom_slice(const fs::path& path, const SliceSpec& s) {
  gdcm::Writer writer;
  gdcm::File& file = writer.GetFile();
  gdcm::DataSet& ds = file.GetDataSet();
  auto put = [&](std::uint16_t g, std::uint16_t e, gdcm::VR vr, std::string v) {
    if (v.size() % 2) v += vr == gdcm::VR::UI ? '\0' : ' ';
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(vr);
    de.SetByteValue(v.data(), static_cast<std::uint32_t>(v.size()));
    ds.Replace(de);
  };
  auto put_us = [&](std::uint16_t g, std::uint16_t e, std::uint16_t v) {
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(gdcm::VR::US);
    de.SetByteValue(reinterpret_cast<const char*>(&v), 2);
    ds.Replace(de);
  };
  static int instance = 0;
  put(0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage
  put(0x0008, 0x0018, gdcm::VR::UI, fmt::format("1.2.826.0.1.3680043.2.1125.8.{}", ++instance));
  put(0x0008, 0x0060, gdcm::VR::CS, s.modality);
  put(0x0008, 0x103E, gdcm::VR::LO, s.description);
  put(0x0020, 0x000E, gdcm::VR::UI, s.series_uid);
  put(0x0020, 0x0032, gdcm::VR::DS, ds_triple(s.ipp));
  put(0x0020, 0x0037, gdcm::VR::DS, ds_triple(s.row_dir) + "\\" + ds_triple(s.col_dir));
  if (s.frames != 1) put(0x0028, 0x0008, gdcm::VR::IS, std::to_string(s.frames));
  put(0x0028, 0x0030, gdcm::VR::DS, fmt::format("{}\\{}", s.row_spacing, s.col_spacing));
  put(0x0028, 0x1052, gdcm::VR::DS, fmt::format("{}", s.intercept));
  put(0x0028, 0x1053, gdcm::VR::DS, fmt::format("{}", s.slope));
  put(0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
  put_us(0x0028, 0x0002, 1);
  put_us(0x0028, 0x0010, static_cast<std::uint16_t>(s.rows));
  put_us(0x0028, 0x0011, static_cast<std::uint16_t>(s.cols));
  put_us(0x0028, 0x0100, 16);
  put_us(0x0028, 0x0101, 16);
  put_us(0x0028, 0x0102, 15);
  put_us(0x0028, 0x0103, s.is_signed ? 1 : 0);
  std::vector<std::uint16_t> px(static_cast<std::size_t>(s.rows * s.cols * s.frames), 0);
  for (std::size_t n = 0; n < px.size() && n < s.stored.size(); ++n)
    px[n] = static_cast<std::uint16_t>(s.stored[n]);  // two's complement for signed values
  gdcm::DataElement pixels(gdcm::Tag(0x7FE0, 0x0010));
  pixels.SetVR(gdcm::VR::OW);
  pixels.SetByteValue(reinterpret_cast<const char*>(px.data()), static_cast<std::uint32_t>(px.size() * 2));
  ds.Replace(pixels);
  file.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  writer.SetFileName(path.string().c_str());
  ASSERT_TRUE(writer.Write()) << path;
}

// Slice k of the reference series: stored value 1024 + 100 k + 10 j + i, i.e. HU 100 k + 10 j + i.
SliceSpec reference_slice(int k, double z) {
  SliceSpec s;
  s.ipp = {-12.5, 30.0, z};
  for (int j = 0; j < s.rows; ++j)
    for (int i = 0; i < s.cols; ++i) s.stored.push_back(1024 + 100 * k + 10 * j + i);
  return s;
}

// Writes slices at the given z positions under names that do not follow the position order.
std::vector<fs::path> write_series(const fs::path& folder, const std::vector<double>& z, const std::string& prefix = "",
                                   SliceSpec base = {}) {
  std::vector<fs::path> paths;
  for (std::size_t k = 0; k < z.size(); ++k) {
    SliceSpec s = reference_slice(static_cast<int>(k), z[k]);
    s.series_uid = base.series_uid;
    s.description = base.description;
    // Name order reverses position order, so a reader that sorts by name fails the tests.
    fs::path p = folder / fmt::format("{}im{:02d}.dcm", prefix, static_cast<int>(z.size() - k));
    write_dicom_slice(p, s);
    paths.push_back(p);
  }
  return paths;
}

template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

TEST(DicomSeries, SortsByPositionAndAppliesRescale) {
  ScratchDir dir;
  // Written in shuffled order: positions 14, 10, 18, 12, 16 (slice index k follows position).
  const std::vector<int> order = {2, 0, 4, 1, 3};
  for (int k : order) {
    SliceSpec s = reference_slice(k, 10.0 + 2.0 * k);
    write_dicom_slice(dir / fmt::format("slice_{}.dcm", (k * 7) % 5), s);
  }
  ivorybill::testing::write_text(dir / "notes.txt", "not a slice\n");  // skipped: no DICM magic
  ivorybill::testing::write_text(dir / "README", "scanned 2021\n");    // skipped too: no extension, no DICM

  std::vector<double> fractions;
  ReadResult r = read_dicom_series(dir.path(), {}, [&](std::string_view task, double f) {
    EXPECT_EQ(task, "read DICOM");
    fractions.push_back(f);
    return true;
  });
  const ImageGeometry& g = r.volume.geometry;
  EXPECT_EQ(g.dims, (std::array<std::int64_t, 3>{4, 3, 5}));
  EXPECT_NEAR(g.spacing.x, 0.25, 1e-12);  // column spacing = PixelSpacing[1]
  EXPECT_NEAR(g.spacing.y, 0.5, 1e-12);   // row spacing = PixelSpacing[0]
  EXPECT_NEAR(g.spacing.z, 2.0, 1e-9);
  EXPECT_NEAR(glm::length(g.origin - glm::dvec3(-12.5, 30.0, 10.0)), 0.0, 1e-9);
  for (int c = 0; c < 3; ++c)
    for (int rr = 0; rr < 3; ++rr) EXPECT_NEAR(g.direction[c][rr], c == rr ? 1.0 : 0.0, 1e-12);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) EXPECT_EQ(r.volume.at(i, j, k), 100 * k + 10 * j + i) << i << j << k;
  ASSERT_EQ(r.header.files.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(r.header.files[k].filename(), fmt::format("slice_{}.dcm", (k * 7) % 5));
  EXPECT_EQ(r.header.scalar_type, "uint16");
  EXPECT_EQ(r.header.format, VolumeFormat::dicom);
  EXPECT_FALSE(r.header.compressed);
  EXPECT_DOUBLE_EQ(r.header.rescale_intercept, -1024.0);
  EXPECT_CONTAINS(r.header.description, "1.2.826.0.1.3680043.2.1125.7.1");
  ASSERT_EQ(fractions.size(), 6u);
  EXPECT_DOUBLE_EQ(fractions.front(), 0.0);
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  // Index (1, 2, 3) lands at origin + (0.25, 1.0, 6.0) mm.
  glm::dvec3 p = g.index_to_physical({1, 2, 3});
  EXPECT_NEAR(glm::length(p - glm::dvec3(-12.25, 31.0, 16.0)), 0.0, 1e-9);
}

TEST(DicomSeries, HeaderMatchesReadWithoutPixelData) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1.5, 3, 4.5});
  VolumeHeader h = read_dicom_series_header(dir.path(), {});
  EXPECT_EQ(h.geometry.dims, (std::array<std::int64_t, 3>{4, 3, 4}));
  EXPECT_NEAR(h.geometry.spacing.z, 1.5, 1e-9);
  EXPECT_EQ(h.bytes_per_voxel, 2);
  EXPECT_GT(h.file_bytes, 4u * 24u);
  ASSERT_EQ(h.files.size(), 4u);
  EXPECT_EQ(h.files.front().filename(), "im04.dcm");  // position 0 was written last, as im04
  ReadResult r = read_dicom_series(dir.path(), {}, {});
  EXPECT_TRUE(r.volume.geometry.same_grid(h.geometry));
}

TEST(DicomSeries, ObliqueOrientationSortsAlongNormal) {
  ScratchDir dir;
  const double c = std::sqrt(0.5);
  const glm::dvec3 row{c, c, 0}, col{0, 0, -1};
  const glm::dvec3 normal = glm::cross(row, col);  // (-c, c, 0)
  const glm::dvec3 base{5, -7, 40};
  const double spacing = 1.25;
  for (int k : {3, 1, 0, 2}) {
    SliceSpec s = reference_slice(k, 0);
    s.row_dir = row;
    s.col_dir = col;
    s.ipp = base + spacing * k * normal;
    write_dicom_slice(dir / fmt::format("x{}.dcm", 3 - k), s);
  }
  ReadResult r = read_dicom_series(dir.path(), {}, {});
  const ImageGeometry& g = r.volume.geometry;
  EXPECT_NEAR(glm::length(g.direction[0] - row), 0, 1e-6);
  EXPECT_NEAR(glm::length(g.direction[1] - col), 0, 1e-6);
  EXPECT_NEAR(glm::length(g.direction[2] - normal), 0, 1e-6);
  EXPECT_NEAR(glm::length(g.origin - base), 0, 1e-6);
  EXPECT_NEAR(g.spacing.z, spacing, 1e-6);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(r.volume.at(3, 2, k), 100 * k + 23);
  // The last voxel's centre: base + 3·0.25·row + 2·0.5·col + 3·1.25·normal.
  glm::dvec3 expected = base + 0.75 * row + 1.0 * col + 3.75 * normal;
  EXPECT_NEAR(glm::length(g.index_to_physical({3, 2, 3}) - expected), 0, 1e-6);
}

TEST(DicomSeries, SignedPixelsUseEachSlicesOwnRescale) {
  ScratchDir dir;
  for (int k = 0; k < 3; ++k) {
    SliceSpec s;
    s.is_signed = true;
    s.ipp = {0, 0, 0.5 * k};
    s.slope = k == 1 ? 2.0 : 1.0;
    s.intercept = k == 1 ? -10.0 : 0.0;
    s.stored.assign(12, -500 + k);  // slice 1: 2·(-499) - 10 = -1008 HU
    write_dicom_slice(dir / fmt::format("s{}.dcm", k), s);
  }
  ReadResult r = read_dicom_series(dir.path(), {}, {});
  EXPECT_EQ(r.header.scalar_type, "int16");
  EXPECT_EQ(r.volume.at(0, 0, 0), -500);
  EXPECT_EQ(r.volume.at(2, 1, 1), -1008);
  EXPECT_EQ(r.volume.at(3, 2, 2), -498);
  EXPECT_CONTAINS(r.header.description, "vary per slice");
}

TEST(DicomSeries, ReadsCompressedTransferSyntax) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1, 2});
  // Re-encode the middle slice as RLE Lossless, an encapsulated (compressed) transfer syntax.
  fs::path middle = dir / "im02.dcm";
  gdcm::ImageReader reader;
  reader.SetFileName(middle.string().c_str());
  ASSERT_TRUE(reader.Read());
  gdcm::ImageChangeTransferSyntax change;
  change.SetTransferSyntax(gdcm::TransferSyntax::RLELossless);
  change.SetInput(reader.GetImage());
  ASSERT_TRUE(change.Change());
  gdcm::ImageWriter writer;
  writer.SetFile(reader.GetFile());
  writer.SetImage(change.GetOutput());
  writer.SetFileName(middle.string().c_str());
  ASSERT_TRUE(writer.Write());

  ReadResult r = read_dicom_series(dir.path(), {}, {});
  EXPECT_TRUE(r.header.compressed);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(r.volume.at(1, 2, k), 100 * k + 21);
}

// A header edited without its pixels: the transfer syntax says JPEG Baseline, the pixel data are plain.
TEST(DicomSeries, CompressedTransferSyntaxOverPlainPixelsIsRefused) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1, 2});
  const fs::path middle = dir / "im02.dcm";
  {
    gdcm::Reader reader;
    reader.SetFileName(middle.string().c_str());
    ASSERT_TRUE(reader.Read());
    reader.GetFile().GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::JPEGBaselineProcess1);
    gdcm::Writer writer;
    writer.SetFile(reader.GetFile());
    writer.SetFileName(middle.string().c_str());
    ASSERT_TRUE(writer.Write());
  }
  for (auto read : {std::function<void()>([&] { read_dicom_series(dir.path(), {}, {}); }),
                    std::function<void()>([&] { read_dicom_series_header(dir.path(), {}); })}) {
    const std::string e = error_of<InvalidInputError>(read);
    EXPECT_CONTAINS(e, "im02.dcm");
    EXPECT_CONTAINS(e, "1.2.840.10008.1.2.4.50 (JPEG Baseline");
    EXPECT_CONTAINS(e, "holds 24 plain bytes, not compressed fragments");
    EXPECT_CONTAINS(e, "dcmodify");
  }
}

TEST(DicomSeries, DuplicatedPositionNamesBothFiles) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1, 2, 2, 3});  // im02 and im03 share z = 2
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "im02.dcm");
  EXPECT_CONTAINS(msg, "im03.dcm");
  EXPECT_CONTAINS(msg, "same position");
  EXPECT_CONTAINS(msg, "2.0000");
}

TEST(DicomSeries, MissingSliceNamesTheFilesAroundTheGap) {
  ScratchDir dir;
  write_series(dir.path(), {0, 2, 4, 8, 10});  // z = 6 is missing, between im03 (z 4) and im02 (z 8)
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series(dir.path(), {}, {}); });
  EXPECT_CONTAINS(msg, "missing slice");
  EXPECT_CONTAINS(msg, "im03.dcm");
  EXPECT_CONTAINS(msg, "im02.dcm");
  EXPECT_CONTAINS(msg, "about 1 slice");
}

TEST(DicomSeries, NonUniformSpacingReportsMinMedianMax) {
  ScratchDir dir;
  write_series(dir.path(), {0, 2, 4, 6.3, 8.3});
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "non-uniform slice spacing");
  EXPECT_CONTAINS(msg, "im03.dcm");  // z 4
  EXPECT_CONTAINS(msg, "im02.dcm");  // z 6.3
  EXPECT_CONTAINS(msg, "2.0000/2.0000/2.3000");
}

TEST(DicomSeries, SmallPositionJitterIsAccepted) {
  ScratchDir dir;
  write_series(dir.path(), {0, 2.005, 4, 5.998, 8});  // within 1 % of 2 mm
  VolumeHeader h = read_dicom_series_header(dir.path(), {});
  EXPECT_NEAR(h.geometry.spacing.z, 2.0, 0.01);
}

TEST(DicomSeries, MixedSeriesNeedASeriesUid) {
  ScratchDir dir;
  SliceSpec a, b;
  a.series_uid = "1.2.3.100";
  a.description = "head";
  b.series_uid = "1.2.3.200";
  b.description = "scout";
  write_series(dir.path(), {0, 1, 2}, "a_", a);
  write_series(dir.path(), {0, 5}, "b_", b);

  std::string msg = error_of<ConfigError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "2 DICOM series");
  EXPECT_CONTAINS(msg, "load.series_uid");
  EXPECT_CONTAINS(msg, "1.2.3.100 — 3 slice(s), description \"head\", modality CT");
  EXPECT_CONTAINS(msg, "1.2.3.200 — 2 slice(s), description \"scout\", modality CT");

  ReadOptions options;
  options.series_uid = "1.2.3.100";
  ReadResult r = read_dicom_series(dir.path(), options, {});
  EXPECT_EQ(r.volume.geometry.dims[2], 3);
  for (const auto& f : r.header.files) EXPECT_TRUE(f.filename().string().starts_with("a_")) << f;

  options.series_uid = "1.2.3.300";
  msg = error_of<ConfigError>([&] { read_dicom_series(dir.path(), options, {}); });
  EXPECT_CONTAINS(msg, "'1.2.3.300' is not among");
  EXPECT_CONTAINS(msg, "1.2.3.100");
  EXPECT_CONTAINS(msg, "1.2.3.200");
}

TEST(DicomSeries, ZeroByteFileIsNamed) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1, 2});
  ivorybill::testing::write_bytes(dir / "im09.dcm", "", 0);
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "im09.dcm");
  EXPECT_CONTAINS(msg, "empty (0 bytes)");
}

TEST(DicomSeries, WrongMagicIsNamed) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1});
  std::string junk(300, 'x');
  ivorybill::testing::write_bytes(dir / "im07.dcm", junk.data(), junk.size());
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "im07.dcm");
  EXPECT_CONTAINS(msg, "wrong magic");
  EXPECT_CONTAINS(msg, "'xxxx'");
}

TEST(DicomSeries, TruncatedPixelDataIsNamed) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0, 1, 2});
  fs::resize_file(paths[1], fs::file_size(paths[1]) - 10);
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series(dir.path(), {}, {}); });
  EXPECT_CONTAINS(msg, paths[1].string());
  EXPECT_CONTAINS(msg, "truncated pixel data");
  EXPECT_CONTAINS(msg, "24 bytes");
}

TEST(DicomSeries, TruncatedHeaderIsNamed) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0, 1, 2});
  fs::resize_file(paths[0], 200);  // cut inside the file meta information
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
}

// GDCM aborts on files that end inside a data element; the reader must report every such cut instead.
TEST(DicomSeries, FileCutAtAnyByteIsAnErrorNotACrash) {
  ScratchDir source;
  write_series(source.path(), {0});
  std::vector<char> bytes(fs::file_size(source / "im01.dcm"));
  {
    std::ifstream in(source / "im01.dcm", std::ios::binary);
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    ScratchDir dir;
    ivorybill::testing::write_bytes(dir / "cut.dcm", bytes.data(), length);
    std::string msg = error_of<InvalidInputError>([&] { read_dicom_series(dir.path(), {}, {}); });
    EXPECT_CONTAINS(msg, "cut.dcm");
  }
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Offset of the explicit VR little endian element (group, element) in a file's bytes.
std::size_t element_offset(const std::string& bytes, std::uint16_t group, std::uint16_t element) {
  const char tag[4] = {static_cast<char>(group & 0xff), static_cast<char>(group >> 8),
                       static_cast<char>(element & 0xff), static_cast<char>(element >> 8)};
  const std::size_t at = bytes.find(std::string(tag, 4), 132);
  EXPECT_NE(at, std::string::npos);
  return at;
}

// Found by fuzzing (tests/fuzz/fuzz_dicom.cpp): a data set whose VR bytes are neither a VR nor, read as implicit
// VR, valid lengths was left to GDCM, which allocated what the garbage declared (1 GB for a 710-byte file, 20 s).
TEST(DicomSeries, GarbageVrIsAnErrorBeforeGdcmAllocates) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  std::string bytes = read_bytes(paths[0]);
  const std::size_t at = element_offset(bytes, 0x0008, 0x0060);  // Modality, CS
  bytes[at + 4] = ' ';
  bytes[at + 5] = '\0';
  bytes[at + 6] = '\xff';  // as an implicit VR length: far past the end of the file
  bytes[at + 7] = '\x7f';
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
  EXPECT_CONTAINS(msg, fmt::format("the data element at byte {} has no valid VR (bytes 0x20 0x00)", at));
  EXPECT_CONTAINS(msg, "read as implicit VR the data set is not valid either");
}

// Also found by fuzzing: GDCM stops the process on an assertion when a file meta element has no VR.
TEST(DicomSeries, FileMetaElementWithoutVrIsAnErrorNotACrash) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  const std::string original = read_bytes(paths[0]);
  std::string bytes = original;
  const std::size_t at = element_offset(bytes, 0x0002, 0x0003);  // Media Storage SOP Instance UID
  bytes[at + 4] = '1';
  bytes[at + 5] = '1';
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg,
                  fmt::format("the file meta information element at byte {} has no valid VR (bytes 0x31 0x31)", at));
  // Two capital letters that are no VR ("EI" for the transfer syntax's UI) stop GDCM the same way.
  bytes = original;
  const std::size_t ts = element_offset(bytes, 0x0002, 0x0010);
  bytes[ts + 4] = 'E';
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg,
                  fmt::format("the file meta information element at byte {} has no valid VR (bytes 0x45 0x49)", ts));
}

// Also found by fuzzing (the file kept in tests/fuzz/open_findings until this fix): a file meta group that
// starts over, (0002,0000) again after the transfer syntax, made GDCM fail an assertion that ends the process.
TEST(DicomSeries, FileMetaGroupOutOfOrderIsAnErrorNotACrash) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  std::string bytes = read_bytes(paths[0]);
  const std::size_t group_length = element_offset(bytes, 0x0002, 0x0000);
  const std::size_t ts = element_offset(bytes, 0x0002, 0x0010);
  const std::size_t after_ts = ts + 8 + static_cast<unsigned char>(bytes[ts + 6]);
  // A copy of the first meta element, (0002,0000) UL 4, right after the transfer syntax.
  bytes.insert(after_ts, bytes.substr(group_length, 12));
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  const std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
  EXPECT_CONTAINS(msg, fmt::format("the file meta information element (0002,0000) at byte {} follows (0002,0010); "
                                   "DICOM orders elements by ascending tag",
                                   after_ts));
}

// Also found by fuzzing: an item tag in the data set itself, outside any sequence, was left to GDCM, which read the
// bytes after it as a length of 673 MB and allocated it.
TEST(DicomSeries, ItemTagOutsideASequenceIsAnError) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  std::string bytes = read_bytes(paths[0]);
  const std::size_t at = element_offset(bytes, 0x0008, 0x0060);          // Modality, in the data set
  bytes.insert(at, std::string("\xfe\xff\xed\xfa\x00\x00\x00\x40", 8));  // (FFFE,FAED), length 1 GB
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  const std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
  EXPECT_CONTAINS(msg, fmt::format("item tag (FFFE,FAED) at byte {} outside a sequence", at));
}

// Also found by fuzzing: a file whose "DICM" is followed by no file meta group, or by one without a transfer
// syntax, left GDCM to guess the encoding; guessing big endian it allocated a garbage length of 2.5 GB.
TEST(DicomSeries, FileMetaGroupAndTransferSyntaxAreRequired) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  const std::string original = read_bytes(paths[0]);
  std::string bytes = original;
  bytes[132] = '\x02';
  bytes[133] = '\xf7';  // group F702 where 0002 belongs
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
  EXPECT_CONTAINS(msg, "no file meta information after 'DICM': group 0002 expected at byte 132, found group F702");
  bytes = original;
  bytes[element_offset(bytes, 0x0002, 0x0010) + 2] = '\x11';  // (0002,0010) becomes (0002,0011)
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "the file meta information has no Transfer Syntax UID (0002,0010)");
}

// Also found by fuzzing: garbage that reads as a valid implicit VR data set by chance, one element whose length
// reaches the end of the file, was taken as written implicit, and GDCM, reading it as explicit, allocated 841 MB.
TEST(DicomSeries, AnImplicitReadingWithoutPixelDataIsNoImage) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  std::string bytes = read_bytes(paths[0]);
  const std::size_t group_length = element_offset(bytes, 0x0002, 0x0000);
  std::uint32_t meta_bytes = 0;
  std::memcpy(&meta_bytes, bytes.data() + group_length + 8, 4);
  const std::size_t data_set = group_length + 12 + meta_bytes;
  // The first data-set element's VR and length bytes become one implicit length: to the end of the file.
  const auto rest = static_cast<std::uint32_t>(bytes.size() - data_set - 8);
  std::memcpy(bytes.data() + data_set + 4, &rest, 4);
  ASSERT_FALSE(std::isupper(static_cast<unsigned char>(bytes[data_set + 4])) &&
               std::isupper(static_cast<unsigned char>(bytes[data_set + 5])));  // no VR any more
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  const std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
  EXPECT_CONTAINS(msg, fmt::format("the data element at byte {} has no valid VR", data_set));
  EXPECT_CONTAINS(msg, "read as implicit VR the data set holds no Pixel Data (7FE0,0010)");
}

// Also found by fuzzing: an Image Position (Patient) written with VR DT stopped the process on a GDCM assertion
// (its typed attribute accepts DS only) when the image was read.
TEST(DicomSeries, AnImageElementOfTheWrongVrIsAnErrorNotACrash) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  std::string bytes = read_bytes(paths[0]);
  const std::size_t at = element_offset(bytes, 0x0020, 0x0032);
  ASSERT_EQ(bytes.substr(at + 4, 2), "DS");
  bytes[at + 5] = 'T';
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  const std::string msg = error_of<InvalidInputError>([&] { read_dicom_series(dir.path(), {}, {}); });
  EXPECT_CONTAINS(msg, paths[0].string());
  EXPECT_CONTAINS(msg, fmt::format("ImagePositionPatient (0020,0032) at byte {} has VR DT; DICOM gives it VR DS", at));
}

// Also found by fuzzing: an element of group FFFF, which DICOM reserves, sent GDCM into the same allocation.
TEST(DicomSeries, ReservedGroupIsAnError) {
  ScratchDir dir;
  auto paths = write_series(dir.path(), {0});
  std::string bytes = read_bytes(paths[0]);
  const std::size_t at = element_offset(bytes, 0x0008, 0x0060);
  bytes[at] = '\xff';
  bytes[at + 1] = '\xff';
  ivorybill::testing::write_bytes(paths[0], bytes.data(), bytes.size());
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series(dir.path(), {}, {}); });
  EXPECT_CONTAINS(msg, fmt::format("data element (FFFF,0060) at byte {} is in group FFFF, which DICOM reserves", at));
}

TEST(DicomSeries, FolderWithoutDicomIsInvalid) {
  ScratchDir dir;
  ivorybill::testing::write_text(dir / "readme.txt", "hello\n");
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "no DICOM image file");
  EXPECT_CONTAINS(msg, dir.path().string());
}

TEST(DicomSeries, DifferentSliceSizeIsNamed) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1});
  SliceSpec s = reference_slice(2, 2);
  s.rows = 5;
  write_dicom_slice(dir / "im00.dcm", s);
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "im00.dcm");
  EXPECT_CONTAINS(msg, "5 × 4");
  EXPECT_CONTAINS(msg, "3 × 4");
}

TEST(DicomSeries, DifferentOrientationIsNamed) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1});
  SliceSpec s = reference_slice(2, 2);
  s.row_dir = {0, 1, 0};
  s.col_dir = {1, 0, 0};
  write_dicom_slice(dir / "im05.dcm", s);
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "im05.dcm");
  EXPECT_CONTAINS(msg, "ImageOrientationPatient");
}

TEST(DicomSeries, MultiFrameIsNotSupported) {
  ScratchDir dir;
  SliceSpec s = reference_slice(0, 0);
  s.frames = 3;
  write_dicom_slice(dir / "cine.dcm", s);
  std::string msg = error_of<InvalidInputError>([&] { read_dicom_series_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "cine.dcm");
  EXPECT_CONTAINS(msg, "NumberOfFrames (0028,0008) is 3");
  EXPECT_CONTAINS(msg, "not supported");
}

TEST(DicomSeries, MemoryLimitIsCheckedBeforeAllocating) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1, 2});
  ReadOptions options;
  options.memory_limit_bytes = 50;  // the volume alone needs 4·3·3·2 = 72 bytes
  EXPECT_THROW(read_dicom_series(dir.path(), options, {}), ResourceError);
}

TEST(DicomSeries, CallbackCanCancel) {
  ScratchDir dir;
  write_series(dir.path(), {0, 1, 2});
  EXPECT_THROW(read_dicom_series(dir.path(), {}, [](std::string_view, double f) { return f < 0.3; }), CancelledError);
}

TEST(DicomSeries, MissingFolderIsAnIoError) {
  ScratchDir dir;
  EXPECT_THROW(read_dicom_series_header(dir / "nope", {}), IOError);
}

}  // namespace
}  // namespace ivorybill::io
