// Deflate helpers for the readers and the NRRD writer. Inflation is capped at the size a header declares:
// a stream that would inflate past it is malformed (or a decompression bomb) and is refused as soon as
// the first extra byte appears, so a hostile file can neither exhaust memory nor keep us busy.
//
// Two ways to inflate: streamed through zlib in pieces of a few MiB (inflate_exactly: memory stays at one
// piece), and whole-buffer with libdeflate (inflate_buffer_exactly, inflate_file_exactly: the compressed
// bytes and the whole output in memory at once, which a header's declared size makes possible; about twice
// as fast as zlib on a CT volume, docs/io.md). A stream libdeflate refuses — corrupt, truncated, larger than
// declared, or anything it cannot take — goes to zlib, which either reads it or names the fault with the
// same messages as the streamed path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <istream>
#include <string>
#include <string_view>

namespace ivorybill::io {

// Receives decompressed bytes in pieces of at most a few MiB.
using ByteSink = std::function<void(const unsigned char* data, std::size_t bytes)>;

// Inflates the gzip or zlib stream (detected from its first bytes) that starts at the current position of
// `in`, reading at most `max_compressed_bytes` from it, and hands exactly `expected_bytes` decompressed
// bytes to `sink`. Concatenated gzip members are followed. Throws InvalidInputError naming `file` and
// `field` when the stream is corrupt, ends short ("truncated", with expected and actual byte counts),
// inflates past `expected_bytes`, or is followed (within `max_compressed_bytes`) by bytes that start no
// further gzip member: trailing junk.
void inflate_exactly(std::istream& in, std::uint64_t max_compressed_bytes, std::uint64_t expected_bytes,
                     const ByteSink& sink, const std::filesystem::path& file, std::string_view field);

enum class InflateMethod { libdeflate, zlib };  // which library produced the bytes (tests, benchmarks)

// Inflates the gzip or zlib stream in compressed[0, compressed_bytes) into out[0, expected_bytes), which the
// caller sized from its header. Concatenated gzip members are followed; bytes after the last member that
// do not start another are an error, as on the streamed path. Throws InvalidInputError as inflate_exactly
// does (naming `file` and `field`). `out` may be written even when it throws, but never past expected_bytes.
InflateMethod inflate_buffer_exactly(const unsigned char* compressed, std::size_t compressed_bytes, unsigned char* out,
                                     std::uint64_t expected_bytes, const std::filesystem::path& file,
                                     std::string_view field);

// The same for the stream stored in bytes [offset, offset + compressed_bytes) of `file`, mapped read-only
// rather than copied (io/mapped_file.h).
InflateMethod inflate_file_exactly(const std::filesystem::path& file, std::uint64_t offset,
                                   std::uint64_t compressed_bytes, unsigned char* out, std::uint64_t expected_bytes,
                                   std::string_view field);

// The first `bytes` decompressed bytes of the stream at the current position of `in` (fewer when the
// stream is shorter), inflating no more than needed: for headers inside .nii.gz files.
std::string inflate_prefix(std::istream& in, std::size_t bytes, const std::filesystem::path& file);

// True when `data` starts with the gzip magic bytes 1f 8b.
bool looks_like_gzip(std::string_view data);

// Compresses a stream of bytes into gzip (or zlib) format, passing compressed pieces to `out` as they
// fill, so the compressed file never needs to be held whole.
class DeflateWriter {
 public:
  enum class Wrapper { gzip, zlib };
  DeflateWriter(ByteSink out, int level, Wrapper wrapper = Wrapper::gzip);
  DeflateWriter(const DeflateWriter&) = delete;
  DeflateWriter& operator=(const DeflateWriter&) = delete;
  ~DeflateWriter();

  void write(const void* data, std::size_t bytes);
  void finish();  // flushes the end of the stream; call once, after the last write()

 private:
  void pump(int flush);
  struct State;
  State* state_;
  ByteSink out_;
};

}  // namespace ivorybill::io
