#include "io/tiff_stack.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tiffio.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::io {
namespace {

namespace fs = std::filesystem;
using ivorybill::testing::ScratchDir;

// One TIFF slice written with libtiff; `data` holds width × height × samples values of `bits` bits.
struct TiffSpec {
  std::uint32_t width = 4, height = 3;
  std::uint16_t bits = 16;
  std::uint16_t sample_format = SAMPLEFORMAT_UINT;
  std::uint16_t samples = 1;
  std::uint16_t photometric = PHOTOMETRIC_MINISBLACK;
  std::uint16_t compression = COMPRESSION_NONE;
  std::uint32_t rows_per_strip = 1;
  std::uint32_t tile = 0;  // tile width and length (multiple of 16); 0: strips
  std::vector<unsigned char> data;
};

template <class T>
std::vector<unsigned char> bytes_of(const std::vector<T>& values) {
  std::vector<unsigned char> b(values.size() * sizeof(T));
  std::memcpy(b.data(), values.data(), b.size());
  return b;
}

void write_tiff(const fs::path& path, const TiffSpec& s) {
  TIFF* tif = TIFFOpen(path.string().c_str(), "w");
  ASSERT_NE(tif, nullptr) << path;
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, s.width);
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, s.height);
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, s.bits);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, s.samples);
  TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, s.sample_format);
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, s.photometric);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, s.compression);
  const std::size_t pixel_bytes = s.bits / 8 * s.samples;
  const std::size_t row_bytes = s.width * pixel_bytes;
  if (s.tile) {
    TIFFSetField(tif, TIFFTAG_TILEWIDTH, s.tile);
    TIFFSetField(tif, TIFFTAG_TILELENGTH, s.tile);
    std::vector<unsigned char> tile(s.tile * s.tile * pixel_bytes);
    for (std::uint32_t y = 0; y < s.height; y += s.tile)
      for (std::uint32_t x = 0; x < s.width; x += s.tile) {
        std::fill(tile.begin(), tile.end(), 0);
        for (std::uint32_t r = 0; r < s.tile && y + r < s.height; ++r)
          for (std::uint32_t c = 0; c < s.tile && x + c < s.width; ++c)
            std::memcpy(&tile[(r * s.tile + c) * pixel_bytes], &s.data[(y + r) * row_bytes + (x + c) * pixel_bytes],
                        pixel_bytes);
        ASSERT_GE(TIFFWriteTile(tif, tile.data(), x, y, 0, 0), 0);
      }
  } else {
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, s.rows_per_strip);
    for (std::uint32_t row = 0; row < s.height; ++row) {
      std::vector<unsigned char> line(s.data.begin() + row * row_bytes, s.data.begin() + (row + 1) * row_bytes);
      ASSERT_GE(TIFFWriteScanline(tif, line.data(), row, 0), 0);
    }
  }
  TIFFClose(tif);
}

// Slice k of the reference stack: value 1000 + 100 k + 10 j + i (uint16).
TiffSpec reference_slice(int k, std::uint32_t width = 4, std::uint32_t height = 3) {
  TiffSpec s;
  s.width = width;
  s.height = height;
  std::vector<std::uint16_t> v;
  for (std::uint32_t j = 0; j < height; ++j)
    for (std::uint32_t i = 0; i < width; ++i) v.push_back(static_cast<std::uint16_t>(1000 + 100 * k + 10 * j + i));
  s.data = bytes_of(v);
  return s;
}

ReadOptions with_spacing() {
  ReadOptions o;
  o.spacing = glm::dvec3(0.02, 0.03, 0.05);
  return o;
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

bool has_warning(const ReadResult& r, const std::string& part) {
  for (const auto& w : r.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

TEST(TiffStack, ReadsFolderInNaturalOrder) {
  ScratchDir dir;
  // slice1 ... slice12: name order would put slice10 before slice2.
  for (int k = 0; k < 12; ++k) write_tiff(dir / fmt::format("slice{}.tif", k + 1), reference_slice(k));
  ivorybill::testing::write_text(dir / "log.txt", "reconstruction log\n");  // not a slice
  std::vector<double> fractions;
  ReadResult r = read_tiff_stack(dir.path(), with_spacing(), [&](std::string_view task, double f) {
    EXPECT_EQ(task, "read TIFF");
    fractions.push_back(f);
    return true;
  });
  const ImageGeometry& g = r.volume.geometry;
  EXPECT_EQ(g.dims, (std::array<std::int64_t, 3>{4, 3, 12}));
  EXPECT_EQ(g.spacing, glm::dvec3(0.02, 0.03, 0.05));
  EXPECT_EQ(g.origin, glm::dvec3(0.0));
  EXPECT_EQ(g.direction, glm::dmat3(1.0));
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) ASSERT_EQ(r.volume.at(i, j, k), 1000 + 100 * k + 10 * j + i) << i << j << k;
  ASSERT_EQ(r.header.files.size(), 12u);
  EXPECT_EQ(r.header.files[1].filename(), "slice2.tif");
  EXPECT_EQ(r.header.files[9].filename(), "slice10.tif");
  EXPECT_EQ(r.header.scalar_type, "uint16");
  EXPECT_EQ(r.header.format, VolumeFormat::tiff);
  EXPECT_TRUE(has_warning(r, "taken as HU"));
  EXPECT_TRUE(has_warning(r, "no orientation"));
  EXPECT_EQ(fractions.size(), 13u);
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
}

TEST(TiffStack, PatternScansFromOneAndSaysTheRange) {
  ScratchDir dir;
  fs::create_directory(dir / "scan");
  for (int k = 1; k <= 3; ++k) write_tiff(dir / fmt::format("scan/slice_{:04d}.tif", k), reference_slice(k));
  ReadResult r = read_tiff_stack(dir / "scan/slice_%04d.tif", with_spacing(), {});
  EXPECT_EQ(r.volume.geometry.dims[2], 3);
  EXPECT_EQ(r.volume.at(2, 1, 0), 1000 + 100 + 10 + 2);
  EXPECT_EQ(r.header.files.front().filename(), "slice_0001.tif");
  EXPECT_CONTAINS(r.header.description, "indices 1 … 3");
}

TEST(TiffStack, PatternScansFromZero) {
  ScratchDir dir;
  for (int k = 0; k < 2; ++k) write_tiff(dir / fmt::format("s{}.tiff", k), reference_slice(k));
  VolumeHeader h = read_tiff_stack_header(dir / "s%d.tiff", with_spacing());
  EXPECT_EQ(h.geometry.dims[2], 2);
  EXPECT_CONTAINS(h.description, "indices 0 … 1");
}

TEST(TiffStack, PatternWithAHoleIsAMissingSlice) {
  ScratchDir dir;
  for (int k : {1, 2, 3, 5, 6}) write_tiff(dir / fmt::format("s{:03d}.tif", k), reference_slice(k));
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir / "s%03d.tif", with_spacing()); });
  EXPECT_CONTAINS(msg, "missing slice");
  EXPECT_CONTAINS(msg, "s004.tif");
  EXPECT_CONTAINS(msg, "s005.tif");
}

TEST(TiffStack, FolderWithAMissingSliceNumberIsRefused) {
  ScratchDir dir;
  // s_0001 ... s_0020 without s_0006: stacked as they are, slices 5 and 7 would be taken as neighbours.
  for (int k = 1; k <= 20; ++k)
    if (k != 6) write_tiff(dir / fmt::format("s_{:04d}.tif", k), reference_slice(k));
  const std::string e = error_of<InvalidInputError>([&] { read_tiff_stack(dir.path(), with_spacing(), {}); });
  EXPECT_CONTAINS(e, dir.path().string());
  EXPECT_CONTAINS(e, "missing slice 6 in the numbered series s_0001.tif … s_0020.tif (19 files)");
  EXPECT_EQ(error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); }), e);
  // Two gaps are both named; restoring every file reads all 20 slices in order.
  std::filesystem::remove(dir / "s_0012.tif");
  std::filesystem::remove(dir / "s_0013.tif");
  EXPECT_CONTAINS(error_of<InvalidInputError>([&] { read_tiff_stack(dir.path(), with_spacing(), {}); }),
                  "missing slices 6, 12, 13 in");
  for (int k : {6, 12, 13}) write_tiff(dir / fmt::format("s_{:04d}.tif", k), reference_slice(k));
  ReadResult r = read_tiff_stack(dir.path(), with_spacing(), {});
  ASSERT_EQ(r.volume.geometry.dims[2], 20);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(r.volume.at(1, 2, k), 1000 + 100 * (k + 1) + 21) << k;
}

TEST(TiffStack, FolderNumbersThatRepeatOrNamesWithoutACommonFormAreHandled) {
  ScratchDir dir;
  write_tiff(dir / "s_6.tif", reference_slice(0));
  write_tiff(dir / "s_006.tif", reference_slice(1));
  EXPECT_CONTAINS(error_of<InvalidInputError>([&] { read_tiff_stack(dir.path(), with_spacing(), {}); }),
                  "both carry slice number 6");
  // Names of no common numbered form carry no order to check: read in natural order.
  ScratchDir other;
  write_tiff(other / "top.tif", reference_slice(0));
  write_tiff(other / "bottom2.tif", reference_slice(1));
  EXPECT_EQ(read_tiff_stack(other.path(), with_spacing(), {}).volume.geometry.dims[2], 2);
}

TEST(TiffStack, PatternWithoutMatchesOrConversions) {
  ScratchDir dir;
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir / "x_%02d.tif", with_spacing()); });
  EXPECT_CONTAINS(msg, "x_00.tif");
  EXPECT_CONTAINS(msg, "x_01.tif");
  msg = error_of<ConfigError>([&] { read_tiff_stack_header(dir / "x_%s_%d.tif", with_spacing()); });
  EXPECT_CONTAINS(msg, "%s");
}

TEST(TiffStack, RescaleMapsMicroCtValues) {
  ScratchDir dir;
  TiffSpec s = reference_slice(0);
  std::vector<std::uint16_t> v(12, 50000);
  v[5] = 10000;
  s.data = bytes_of(v);
  write_tiff(dir / "a.tif", s);
  write_tiff(dir / "b.tif", s);

  // Without a rescale 50000 does not fit int16: the message says what to set.
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack(dir.path(), with_spacing(), {}); });
  EXPECT_CONTAINS(msg, "a.tif");
  EXPECT_CONTAINS(msg, "50000");
  EXPECT_CONTAINS(msg, "load.rescale_slope");

  ReadOptions o = with_spacing();
  o.rescale_slope = 0.1;
  o.rescale_intercept = -1000;
  ReadResult r = read_tiff_stack(dir.path(), o, {});
  EXPECT_EQ(r.volume.at(0, 0, 0), 4000);
  EXPECT_EQ(r.volume.at(1, 1, 1), 0);
  EXPECT_DOUBLE_EQ(r.header.rescale_slope, 0.1);
  EXPECT_FALSE(has_warning(r, "taken as HU"));
}

// For calibration from the histogram: uint16 grey values kept exactly (shifted by −32768), no HU warning.
TEST(TiffStack, KeepStoredValuesHoldsUint16GreyValuesExactly) {
  ScratchDir dir;
  TiffSpec s = reference_slice(0);
  std::vector<std::uint16_t> v(12, 50000);
  v[5] = 0;
  v[6] = 65535;
  s.data = bytes_of(v);
  write_tiff(dir / "a.tif", s);
  ReadOptions o = with_spacing();
  o.keep_stored_values = true;
  ReadResult r = read_tiff_stack(dir.path(), o, {});
  EXPECT_EQ(r.volume.at(0, 0, 0), 50000 - 32768);
  EXPECT_EQ(r.volume.at(1, 1, 0), -32768);
  EXPECT_EQ(r.volume.at(2, 1, 0), 32767);
  EXPECT_DOUBLE_EQ(r.header.rescale_slope, 1.0);
  EXPECT_DOUBLE_EQ(r.header.rescale_intercept, -32768.0);
  EXPECT_FALSE(has_warning(r, "taken as HU"));
}

TEST(TiffStack, TiledFloatAndCompressedSignedSlices) {
  ScratchDir dir;
  // 20 × 18 float32 in 16 × 16 tiles: partial tiles on the right and bottom.
  for (int k = 0; k < 2; ++k) {
    TiffSpec s;
    s.width = 20;
    s.height = 18;
    s.bits = 32;
    s.sample_format = SAMPLEFORMAT_IEEEFP;
    s.tile = 16;
    std::vector<float> v;
    for (int j = 0; j < 18; ++j)
      for (int i = 0; i < 20; ++i) v.push_back(-500.25f + 100 * k + 20 * j + i);
    s.data = bytes_of(v);
    write_tiff(dir / fmt::format("f{}.tif", k), s);
  }
  ReadResult r = read_tiff_stack(dir.path(), with_spacing(), {});
  EXPECT_EQ(r.header.scalar_type, "float32");
  EXPECT_EQ(r.volume.at(0, 0, 0), -500);
  EXPECT_EQ(r.volume.at(19, 17, 1), static_cast<std::int16_t>(std::nearbyint(-500.25 + 100 + 340 + 19)));
  EXPECT_EQ(r.volume.at(17, 16, 0), static_cast<std::int16_t>(std::nearbyint(-500.25 + 320 + 17)));

  ScratchDir dir2;
  for (int k = 0; k < 2; ++k) {
    TiffSpec s;
    s.sample_format = SAMPLEFORMAT_INT;
    s.compression = COMPRESSION_ADOBE_DEFLATE;
    s.rows_per_strip = 2;
    std::vector<std::int16_t> v;
    for (int n = 0; n < 12; ++n) v.push_back(static_cast<std::int16_t>(-1024 + n + 50 * k));
    s.data = bytes_of(v);
    write_tiff(dir2 / fmt::format("i{}.tif", k), s);
  }
  r = read_tiff_stack(dir2.path(), with_spacing(), {});
  EXPECT_TRUE(r.header.compressed);
  EXPECT_EQ(r.header.scalar_type, "int16");
  EXPECT_EQ(r.volume.at(3, 2, 1), -1024 + 11 + 50);
}

TEST(TiffStack, EightBitSlices) {
  ScratchDir dir;
  TiffSpec s;
  s.bits = 8;
  s.data.assign(12, 200);
  write_tiff(dir / "a.tif", s);
  ReadResult r = read_tiff_stack(dir.path(), with_spacing(), {});
  EXPECT_EQ(r.header.scalar_type, "uint8");
  EXPECT_EQ(r.volume.at(3, 2, 0), 200);
}

TEST(TiffStack, MismatchedSizesNameTheFirstDifferentFile) {
  ScratchDir dir;
  write_tiff(dir / "s1.tif", reference_slice(0));
  write_tiff(dir / "s2.tif", reference_slice(1));
  write_tiff(dir / "s3.tif", reference_slice(2, 5, 3));
  write_tiff(dir / "s4.tif", reference_slice(3, 6, 3));
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); });
  EXPECT_CONTAINS(msg, "s3.tif: the slice is 5 × 3 16-bit unsigned integer");
  EXPECT_CONTAINS(msg, "s1.tif is 4 × 3");
}

TEST(TiffStack, MissingSpacingIsAConfigError) {
  ScratchDir dir;
  write_tiff(dir / "a.tif", reference_slice(0));
  std::string msg = error_of<ConfigError>([&] { read_tiff_stack_header(dir.path(), {}); });
  EXPECT_CONTAINS(msg, "TIFF stacks carry no slice spacing: set load.spacing: [x, y, z] (mm)");
}

TEST(TiffStack, RgbIsRejectedNamingTheTags) {
  ScratchDir dir;
  TiffSpec s;
  s.bits = 8;
  s.samples = 3;
  s.photometric = PHOTOMETRIC_RGB;
  s.data.assign(4 * 3 * 3, 7);
  write_tiff(dir / "photo.tif", s);
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); });
  EXPECT_CONTAINS(msg, "photo.tif");
  EXPECT_CONTAINS(msg, "SamplesPerPixel 3");
  EXPECT_CONTAINS(msg, "PhotometricInterpretation 2 (RGB)");
}

TEST(TiffStack, UnsupportedSampleTypeIsNamed) {
  ScratchDir dir;
  TiffSpec s;
  s.bits = 32;
  s.sample_format = SAMPLEFORMAT_UINT;
  s.data.assign(4 * 3 * 4, 0);
  write_tiff(dir / "u32.tif", s);
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); });
  EXPECT_CONTAINS(msg, "u32.tif");
  EXPECT_CONTAINS(msg, "BitsPerSample 32 with SampleFormat 1");
}

TEST(TiffStack, BadFilesAreNamedWithoutConsoleNoise) {
  ::testing::internal::CaptureStderr();
  {
    ScratchDir dir;
    write_tiff(dir / "s1.tif", reference_slice(0));
    ivorybill::testing::write_bytes(dir / "s2.tif", "", 0);
    std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); });
    EXPECT_CONTAINS(msg, "s2.tif");
    EXPECT_CONTAINS(msg, "empty (0 bytes)");
  }
  {
    ScratchDir dir;
    std::string junk(64, 'x');
    ivorybill::testing::write_bytes(dir / "s1.tif", junk.data(), junk.size());
    std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); });
    EXPECT_CONTAINS(msg, "s1.tif: cannot be read as TIFF");
    EXPECT_CONTAINS(msg, "magic");
  }
  {
    // libtiff writes the strips first and the directory last: a cut loses the directory.
    ScratchDir dir;
    TiffSpec s = reference_slice(0, 64, 64);
    s.rows_per_strip = 64;
    write_tiff(dir / "big.tif", s);
    fs::resize_file(dir / "big.tif", fs::file_size(dir / "big.tif") - 40);
    std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack(dir.path(), with_spacing(), {}); });
    EXPECT_CONTAINS(msg, "big.tif: cannot be read as TIFF");
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// A minimal little-endian TIFF written byte by byte with the directory before the pixel data, so the
// file can be cut inside the strip while the directory stays intact. `declared` is StripByteCounts.
void write_handmade_tiff(const fs::path& path, std::uint32_t width, std::uint32_t height, std::uint32_t declared,
                         std::size_t written) {
  std::vector<unsigned char> b;
  auto u16 = [&](std::uint32_t v) { b.push_back(v & 0xFF), b.push_back((v >> 8) & 0xFF); };
  auto u32 = [&](std::uint32_t v) { u16(v & 0xFFFF), u16(v >> 16); };
  const std::uint32_t entries = 9, data_offset = 8 + 2 + entries * 12 + 4;
  u16(0x4949);  // "II": little-endian
  u16(42);
  u32(8);
  u16(entries);
  auto entry = [&](std::uint16_t tag, std::uint16_t type, std::uint32_t value) {
    u16(tag), u16(type), u32(1);
    if (type == 3)
      u16(value), u16(0);  // SHORT, left-justified in the value field
    else
      u32(value);  // LONG
  };
  entry(256, 4, width);
  entry(257, 4, height);
  entry(258, 3, 16);           // BitsPerSample
  entry(259, 3, 1);            // Compression: none
  entry(262, 3, 1);            // MinIsBlack
  entry(273, 4, data_offset);  // StripOffsets
  entry(277, 3, 1);            // SamplesPerPixel
  entry(278, 4, height);       // RowsPerStrip
  entry(279, 4, declared);     // StripByteCounts
  u32(0);                      // no next directory
  for (std::size_t n = 0; n < written; ++n) b.push_back(static_cast<unsigned char>(n));
  ivorybill::testing::write_bytes(path, b.data(), b.size());
}

TEST(TiffStack, HandmadeTiffReadsAndItsTruncatedStripIsNamed) {
  ::testing::internal::CaptureStderr();
  ScratchDir dir;
  write_handmade_tiff(dir / "ok.tif", 4, 3, 24, 24);
  ReadResult r = read_tiff_stack(dir.path(), with_spacing(), {});
  EXPECT_EQ(r.volume.at(1, 0, 0), 0x0302);  // bytes 2, 3 little-endian

  ScratchDir cut;
  write_handmade_tiff(cut / "cut.tif", 4, 3, 24, 10);
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack(cut.path(), with_spacing(), {}); });
  EXPECT_CONTAINS(msg,
                  "cut.tif: truncated file: strip 0 declares bytes 122 … 146 (24 bytes) but the file has 132 bytes");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// Every prefix of a real libtiff file (compressed, tiled) is an error naming the file or, when only the
// trailing next-directory pointer is lost, a correct read; never a crash, hang or console output.
TEST(TiffStack, FileCutAtAnyByteIsAnErrorOrCorrect) {
  ScratchDir source;
  TiffSpec s;
  s.width = 20;
  s.height = 18;
  s.tile = 16;
  s.compression = COMPRESSION_ADOBE_DEFLATE;
  std::vector<std::uint16_t> v;
  for (int n = 0; n < 20 * 18; ++n) v.push_back(static_cast<std::uint16_t>(n));
  s.data = bytes_of(v);
  write_tiff(source / "t.tif", s);
  std::vector<char> all(fs::file_size(source / "t.tif"));
  {
    std::ifstream in(source / "t.tif", std::ios::binary);
    in.read(all.data(), static_cast<std::streamsize>(all.size()));
  }
  ::testing::internal::CaptureStderr();
  for (std::size_t length = 0; length < all.size(); ++length) {
    ScratchDir dir;
    ivorybill::testing::write_bytes(dir / "t.tif", all.data(), length);
    try {
      ReadResult r = read_tiff_stack(dir.path(), with_spacing(), {});
      EXPECT_EQ(r.volume.at(19, 17, 0), 20 * 18 - 1) << "length " << length;
    } catch (const InvalidInputError& e) {
      EXPECT_CONTAINS(e.what(), "t.tif");
    }
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(TiffStack, EmptyFolderAndMissingFolder) {
  ScratchDir dir;
  std::string msg = error_of<InvalidInputError>([&] { read_tiff_stack_header(dir.path(), with_spacing()); });
  EXPECT_CONTAINS(msg, "no .tif or .tiff file");
  EXPECT_THROW(read_tiff_stack_header(dir / "nope", with_spacing()), IOError);
}

TEST(TiffStack, MemoryLimitAndCancel) {
  ScratchDir dir;
  for (int k = 0; k < 3; ++k) write_tiff(dir / fmt::format("s{}.tif", k), reference_slice(k));
  ReadOptions o = with_spacing();
  o.memory_limit_bytes = 40;
  EXPECT_THROW(read_tiff_stack(dir.path(), o, {}), ResourceError);
  EXPECT_THROW(read_tiff_stack(dir.path(), with_spacing(), [](std::string_view, double f) { return f < 0.5; }),
               CancelledError);
}

}  // namespace
}  // namespace ivorybill::io
