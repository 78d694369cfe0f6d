// Whole-buffer inflation (libdeflate, with zlib as the fallback that names faults) against the streamed zlib
// path: same bytes, same messages, the same bounds on hostile streams.
#include "io/gzip.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

#include "core/error.h"
#include "io/mapped_file.h"
#include "io/nrrd.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;

// Bytes that compress to about half (noise on a smooth ramp, like CT): deflate's blocks of both kinds.
std::string ct_like_bytes(std::size_t voxels, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 20.0);
  std::vector<std::int16_t> v(voxels);
  for (std::size_t n = 0; n < voxels; ++n)
    v[n] = static_cast<std::int16_t>(std::lround(-1000.0 + static_cast<double>(n % 1000) + noise(rng)));
  return encode<std::int16_t>(v);
}

const unsigned char* bytes_of(const std::string& s) { return reinterpret_cast<const unsigned char*>(s.data()); }

// Inflates `stream` declared as `expected` bytes into a buffer with guard bytes after it; checks the guard.
std::string inflate_guarded(const std::string& stream, std::size_t expected, InflateMethod* method = nullptr) {
  std::string out(expected + 64, '\x5a');
  struct GuardCheck {
    const std::string& out;
    std::size_t expected;
    ~GuardCheck() {
      for (std::size_t n = expected; n < out.size(); ++n) EXPECT_EQ(out[n], '\x5a') << "written past the end at " << n;
    }
  } guard{out, expected};
  const InflateMethod m =
      inflate_buffer_exactly(bytes_of(stream), stream.size(), reinterpret_cast<unsigned char*>(out.data()), expected,
                             "s.gz", "the header (sizes 1 2 3)");
  if (method) *method = m;
  return out.substr(0, expected);
}

TEST(Gzip, WholeBufferGivesTheStreamedBytesWithLibdeflate) {
  const std::string data = ct_like_bytes(300'000);
  const std::string gz = compress(data);
  EXPECT_LT(gz.size(), data.size() * 3 / 4);  // really compressed, several deflate blocks
  InflateMethod m{};
  EXPECT_EQ(inflate_guarded(gz, data.size(), &m), data);
  EXPECT_EQ(m, InflateMethod::libdeflate);
  // MetaImage's zlib wrapper takes the same path.
  EXPECT_EQ(inflate_guarded(compress(data, DeflateWriter::Wrapper::zlib), data.size(), &m), data);
  EXPECT_EQ(m, InflateMethod::libdeflate);
}

TEST(Gzip, ConcatenatedMembersAndTrailingBytesAsOnTheStreamedPath) {
  const std::string data = ct_like_bytes(100'000);
  const std::size_t cut = 77'777;
  // `cat a.gz b.gz c.gz`, the last member empty: one stream.
  const std::string gz = compress(data.substr(0, cut)) + compress(data.substr(cut)) + compress("");
  InflateMethod m{};
  EXPECT_EQ(inflate_guarded(gz, data.size(), &m), data);
  EXPECT_EQ(m, InflateMethod::libdeflate);
  // The streamed path reads the same stream to the same bytes.
  auto streamed = [&](const std::string& stream) {
    std::istringstream in(stream);
    std::string out;
    inflate_exactly(
        in, stream.size(), data.size(),
        [&](const unsigned char* d, std::size_t n) { out.append(reinterpret_cast<const char*>(d), n); }, "s.gz", "f");
    return out;
  };
  EXPECT_EQ(streamed(gz), data);
  // Bytes after the last member that start no other are refused on both paths, with their count.
  const std::string trailed = gz + "trailer";
  expect_error<InvalidInputError>([&] { inflate_guarded(trailed, data.size()); },
                                  {"s.gz", "7 bytes follow the end of the compressed data", "sizes 1 2 3"});
  expect_error<InvalidInputError>([&] { streamed(trailed); }, {"s.gz", "7 bytes follow the end"});
  // The same after a zlib stream (MetaImage).
  expect_error<InvalidInputError>(
      [&] { inflate_guarded(compress(data, DeflateWriter::Wrapper::zlib) + "xy", data.size()); },
      {"s.gz", "2 bytes follow the end"});
}

TEST(Gzip, BombIsRefusedWithoutWritingPastTheDeclaredSize) {
  // 10 MB of zeros in ~10 kB, declared as 48 bytes; also a second member that adds one byte too many.
  const std::string bomb = compress(std::string(10'000'000, '\0'));
  expect_error<InvalidInputError>([&] { inflate_guarded(bomb, 48); },
                                  {"s.gz", "inflates past its declared size", "48 bytes", "sizes 1 2 3"});
  const std::string data = ct_like_bytes(24);
  expect_error<InvalidInputError>([&] { inflate_guarded(compress(data) + compress("x"), data.size()); },
                                  {"s.gz", "inflates past its declared size"});
}

TEST(Gzip, TruncatedAndCorruptStreamsAreNamedByTheZlibFallback) {
  const std::string data = ct_like_bytes(50'000);
  const std::string gz = compress(data);
  expect_error<InvalidInputError>([&] { inflate_guarded(gz.substr(0, gz.size() / 2), data.size()); },
                                  {"s.gz", "truncated", "declares 100000 bytes", "compressed stream ends after"});
  // A complete stream that holds fewer bytes than declared.
  expect_error<InvalidInputError>([&] { inflate_guarded(gz, data.size() + 2); },
                                  {"s.gz", "truncated", "declares 100002 bytes", "gzip stream ends after 100000"});
  std::string corrupt = gz;
  for (std::size_t n = 12; n < corrupt.size() - 8; ++n) corrupt[n] = static_cast<char>(0xff);
  expect_error<InvalidInputError>([&] { inflate_guarded(corrupt, data.size()); }, {"s.gz", "corrupt"});
  expect_error<InvalidInputError>([&] { inflate_guarded("", 10); }, {"s.gz", "truncated"});
}

TEST(Gzip, MappedRangeOfAFile) {
  testing::ScratchDir dir;
  write_file(dir / "f.bin", "0123456789");
  const MappedFileRange r(dir / "f.bin", 3, 5);
  ASSERT_EQ(r.size(), 5u);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(r.data()), r.size()), "34567");
  EXPECT_EQ(MappedFileRange(dir / "f.bin", 10, 0).size(), 0u);
  expect_error<InvalidInputError>([&] { MappedFileRange(dir / "f.bin", 8, 5); }, {"f.bin", "past the end", "10 bytes"});
  expect_error<IOError>([&] { MappedFileRange(dir / "none.bin", 0, 1); }, {"none.bin"});
}

// NRRD volumes through both paths: whole-buffer into the result (int16 as stored; big-endian uint16
// converted in place), and streamed when the memory limit leaves no room for the compressed bytes.
TEST(Gzip, NrrdVolumesReadTheSameByEitherPath) {
  testing::ScratchDir dir;
  const std::size_t voxels = 64 * 48 * 40;
  const std::string data = ct_like_bytes(voxels);
  std::vector<std::int16_t> expected(voxels);
  std::memcpy(expected.data(), data.data(), data.size());
  const std::string header =
      "NRRD0004\ntype: short\ndimension: 3\nspace: LPS\nsizes: 64 48 40\nspace directions: (0.26,0,0) (0,0.26,0) "
      "(0,0,0.518)\nendian: little\nencoding: gzip\n\n";
  const std::string gz = compress(data.substr(0, 100'000)) + compress(data.substr(100'000));  // two members
  write_file(dir / "v.nrrd", header + gz);
  EXPECT_EQ(read_nrrd(dir / "v.nrrd").volume.voxels, expected);

  std::vector<int> stored(expected.begin(), expected.end());
  for (int& s : stored) s += 2000;
  std::string big = header;
  big.replace(big.find("type: short"), 11, "type: ushort");
  big.replace(big.find("endian: little"), 14, "endian: big");
  write_file(dir / "u.nrrd", big + compress(encode<std::uint16_t>(stored, true)));
  ReadOptions shifted;
  shifted.rescale_intercept = -2000;
  EXPECT_EQ(read_nrrd(dir / "u.nrrd", shifted).volume.voxels, expected);

  // Room for the streamed read (the result, a chunk, zlib's buffers: ~5.7 MB here) but not for the
  // compressed bytes beside it: the streamed zlib path reads the same voxels.
  ReadOptions tight;
  const std::uint64_t result = expected.size() * 2;
  tight.memory_limit_bytes = 2 * result + (5u << 20) + (256u << 10) + gz.size() / 2;
  EXPECT_EQ(read_nrrd(dir / "v.nrrd", tight).volume.voxels, expected);
}

}  // namespace
}  // namespace ivorybill::io
