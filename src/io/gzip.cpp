#include "io/gzip.h"

#include <libdeflate.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "io/mapped_file.h"

namespace ivorybill::io {
namespace {

constexpr std::size_t input_chunk = 1u << 20;   // compressed bytes read per refill
constexpr std::size_t output_chunk = 4u << 20;  // decompressed bytes per sink call

std::string zlib_text(const z_stream& z, int code) {
  if (z.msg) return z.msg;
  return fmt::format("zlib error {}", code);
}

// Owns an inflate stream over an istream with a byte budget for the compressed input, or over compressed
// bytes already in memory.
class Inflater {
 public:
  Inflater(std::istream& in, std::uint64_t max_compressed, const std::filesystem::path& file)
      : in_(&in), budget_(max_compressed), file_(file), input_(input_chunk) {
    start();
  }
  Inflater(const unsigned char* compressed, std::size_t bytes, const std::filesystem::path& file)
      : memory_(compressed), budget_(bytes), file_(file) {
    start();
  }
  ~Inflater() { inflateEnd(&z_); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;

  void start() {
    z_.zalloc = Z_NULL;
    z_.zfree = Z_NULL;
    z_.opaque = Z_NULL;
    z_.next_in = Z_NULL;
    z_.avail_in = 0;
    // 15 + 32: zlib or gzip header, detected automatically.
    if (inflateInit2(&z_, 15 + 32) != Z_OK)
      throw Error(fmt::format("{}: zlib could not start inflating", file_.string()));
  }

  // Decompresses into out[0, capacity); returns the bytes produced (0 only at the end of the stream).
  std::size_t read(unsigned char* out, std::size_t capacity) {
    std::size_t produced = 0;
    while (produced < capacity && !ended_) {
      if (z_.avail_in == 0) refill();
      z_.next_out = out + produced;
      z_.avail_out = static_cast<uInt>(std::min<std::size_t>(capacity - produced, std::numeric_limits<uInt>::max()));
      const uInt before = z_.avail_out;
      const uInt in_before = z_.avail_in;
      int rc = inflate(&z_, Z_NO_FLUSH);
      produced += before - z_.avail_out;
      if (rc == Z_STREAM_END) {
        // Another gzip member may follow (files written by `cat a.gz b.gz`).
        if (z_.avail_in == 0) refill();
        if (z_.avail_in >= 2 && z_.next_in[0] == 0x1f && z_.next_in[1] == 0x8b) {
          member_start_ += z_.total_in;
          inflateReset(&z_);
          continue;
        }
        ended_ = true;
        end_offset_ = member_start_ + z_.total_in;
        trailing_ = z_.avail_in + (eof_ ? 0 : budget_);
        break;
      }
      if (rc == Z_BUF_ERROR || (rc == Z_OK && before == z_.avail_out && in_before == z_.avail_in)) {
        if (z_.avail_in == 0 && eof_) {
          truncated_ = true;
          ended_ = true;
          break;
        }
        if (rc == Z_BUF_ERROR && z_.avail_in != 0 && z_.avail_out != 0)
          throw InvalidInputError(
              fmt::format("{}: the compressed data is corrupt (zlib made no progress)", file_.string()));
        continue;
      }
      if (rc != Z_OK)
        throw InvalidInputError(fmt::format("{}: the compressed data is corrupt ({}) after {} compressed bytes",
                                            file_.string(), zlib_text(z_, rc), z_.total_in));
    }
    return produced;
  }

  bool truncated() const { return truncated_; }
  // After the end of the last member: the bytes of the budget that follow it, and where it ended.
  std::uint64_t trailing_bytes() const { return trailing_; }
  std::uint64_t end_offset() const { return end_offset_; }

 private:
  void refill() {
    if (eof_) return;
    if (memory_) {  // hand zlib the next piece of the buffer (avail_in is 32-bit)
      const auto n = static_cast<uInt>(std::min<std::uint64_t>(budget_, 1u << 30));
      z_.next_in = const_cast<unsigned char*>(memory_);
      z_.avail_in = n;
      memory_ += n;
      budget_ -= n;
      eof_ = budget_ == 0;
      return;
    }
    std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(input_.size(), budget_));
    if (want == 0) {
      eof_ = true;
      return;
    }
    in_->read(reinterpret_cast<char*>(input_.data()), static_cast<std::streamsize>(want));
    std::size_t got = static_cast<std::size_t>(in_->gcount());
    if (in_->bad()) throw IOError(fmt::format("cannot read {}", file_.string()));
    budget_ -= got;
    if (got < want || budget_ == 0) eof_ = true;
    z_.next_in = input_.data();
    z_.avail_in = static_cast<uInt>(got);
  }

  std::istream* in_ = nullptr;
  const unsigned char* memory_ = nullptr;  // the rest of an in-memory stream
  std::uint64_t budget_;
  const std::filesystem::path& file_;
  std::vector<unsigned char> input_;
  z_stream z_{};
  bool eof_ = false;
  bool ended_ = false;
  bool truncated_ = false;
  std::uint64_t member_start_ = 0;  // compressed bytes before the current gzip member
  std::uint64_t end_offset_ = 0;
  std::uint64_t trailing_ = 0;
};

// Hands exactly `expected_bytes` from `inflater` to `sink`, or names what is wrong: truncated, or more
// than declared (checked by asking for one byte more, so a bomb is stopped at the first extra byte).
void inflate_with(Inflater& inflater, std::uint64_t expected_bytes, const ByteSink& sink,
                  const std::filesystem::path& file, std::string_view field) {
  std::vector<unsigned char> out(
      static_cast<std::size_t>(std::min<std::uint64_t>(output_chunk, std::max<std::uint64_t>(expected_bytes, 1))));
  std::uint64_t done = 0;
  while (done < expected_bytes) {
    std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(out.size(), expected_bytes - done));
    std::size_t got = inflater.read(out.data(), want);
    if (got == 0) break;
    sink(out.data(), got);
    done += got;
  }
  if (done < expected_bytes)
    throw InvalidInputError(fmt::format(
        "{}: compressed data is truncated: {} declares {} bytes once inflated but the {} stream ends after {} bytes",
        file.string(), field, expected_bytes, inflater.truncated() ? "compressed" : "gzip", done));
  // One more byte tells whether the stream holds more than declared; we stop at the first extra byte.
  unsigned char extra = 0;
  if (inflater.read(&extra, 1) != 0)
    throw InvalidInputError(fmt::format(
        "{}: compressed data inflates past its declared size: {} declares {} bytes but the stream holds more; "
        "refusing to inflate beyond the limit of {} bytes",
        file.string(), field, expected_bytes, expected_bytes));
  // Bytes after the last member that do not start another one. gzip allows members one after another, and
  // those are read; anything else is not part of the data the header describes: a file another file was
  // appended to, a botched transfer, or a stream hiding something. A user would rather hear of it than have
  // a scan read as if nothing were there, and nothing tells us the stream itself is the right one, so it is
  // an error (GNU gzip, too, reports "trailing garbage" and exits with a failure status).
  if (inflater.trailing_bytes() != 0)
    throw InvalidInputError(fmt::format(
        "{}: {} bytes follow the end of the compressed data (which ends after {} compressed bytes) and are not "
        "another gzip member; {} is complete without them. Refusing a file with trailing junk; cut the file to "
        "its compressed stream if the data are otherwise right",
        file.string(), inflater.trailing_bytes(), inflater.end_offset(), field));
}

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

// libdeflate over the whole stream: true when it holds exactly `expected_bytes` (every gzip member
// followed), now in `out`. False for anything else — corrupt, truncated, more than declared — left to
// zlib, which names the fault; libdeflate never writes past out + expected_bytes.
bool libdeflate_inflate(const unsigned char* in, std::size_t in_bytes, unsigned char* out, std::size_t expected_bytes) {
  std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> d(libdeflate_alloc_decompressor());
  if (!d) return false;
  if (!looks_like_gzip({reinterpret_cast<const char*>(in), std::min<std::size_t>(in_bytes, 2)})) {
    std::size_t used_in = 0, used_out = 0;
    return libdeflate_zlib_decompress_ex(d.get(), in, in_bytes, out, expected_bytes, &used_in, &used_out) ==
               LIBDEFLATE_SUCCESS &&
           used_in == in_bytes && used_out == expected_bytes;
  }
  std::size_t in_at = 0, out_at = 0;
  do {
    std::size_t used_in = 0, used_out = 0;
    if (libdeflate_gzip_decompress_ex(d.get(), in + in_at, in_bytes - in_at, out + out_at, expected_bytes - out_at,
                                      &used_in, &used_out) != LIBDEFLATE_SUCCESS)
      return false;
    in_at += used_in;
    out_at += used_out;
    // Another member follows when the next bytes are a gzip header (as zlib's path decides).
  } while (in_bytes - in_at >= 2 && in[in_at] == 0x1f && in[in_at + 1] == 0x8b);
  // Trailing bytes that start no member are left to zlib's path, which refuses them by name.
  return out_at == expected_bytes && in_at == in_bytes;
}

}  // namespace

void inflate_exactly(std::istream& in, std::uint64_t max_compressed_bytes, std::uint64_t expected_bytes,
                     const ByteSink& sink, const std::filesystem::path& file, std::string_view field) {
  Inflater inflater(in, max_compressed_bytes, file);
  inflate_with(inflater, expected_bytes, sink, file, field);
}

InflateMethod inflate_buffer_exactly(const unsigned char* compressed, std::size_t compressed_bytes, unsigned char* out,
                                     std::uint64_t expected_bytes, const std::filesystem::path& file,
                                     std::string_view field) {
  if (expected_bytes <= std::numeric_limits<std::size_t>::max() &&
      libdeflate_inflate(compressed, compressed_bytes, out, static_cast<std::size_t>(expected_bytes)))
    return InflateMethod::libdeflate;
  Inflater inflater(compressed, compressed_bytes, file);
  std::uint64_t at = 0;
  inflate_with(
      inflater, expected_bytes,
      [&](const unsigned char* d, std::size_t n) {
        std::memcpy(out + at, d, n);
        at += n;
      },
      file, field);
  return InflateMethod::zlib;
}

InflateMethod inflate_file_exactly(const std::filesystem::path& file, std::uint64_t offset,
                                   std::uint64_t compressed_bytes, unsigned char* out, std::uint64_t expected_bytes,
                                   std::string_view field) {
  const MappedFileRange compressed(file, offset, compressed_bytes);
  return inflate_buffer_exactly(compressed.data(), compressed.size(), out, expected_bytes, file, field);
}

std::string inflate_prefix(std::istream& in, std::size_t bytes, const std::filesystem::path& file) {
  Inflater inflater(in, std::numeric_limits<std::uint64_t>::max(), file);
  std::string out(bytes, '\0');
  std::size_t done = 0;
  while (done < bytes) {
    std::size_t got = inflater.read(reinterpret_cast<unsigned char*>(out.data()) + done, bytes - done);
    if (got == 0) break;
    done += got;
  }
  out.resize(done);
  return out;
}

bool looks_like_gzip(std::string_view data) {
  return data.size() >= 2 && static_cast<unsigned char>(data[0]) == 0x1f && static_cast<unsigned char>(data[1]) == 0x8b;
}

struct DeflateWriter::State {
  z_stream z{};
  std::vector<unsigned char> buffer = std::vector<unsigned char>(1u << 20);
  bool finished = false;
};

DeflateWriter::DeflateWriter(ByteSink out, int level, Wrapper wrapper) : state_(new State), out_(std::move(out)) {
  if (level < 0 || level > 9) {
    delete state_;
    throw ConfigError(fmt::format("gzip level {} is out of range; it must be between 0 and 9", level));
  }
  int window_bits = wrapper == Wrapper::gzip ? 15 + 16 : 15;
  if (deflateInit2(&state_->z, level, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    delete state_;
    throw Error("zlib could not start compressing");
  }
}

DeflateWriter::~DeflateWriter() {
  deflateEnd(&state_->z);
  delete state_;
}

void DeflateWriter::pump(int flush) {
  z_stream& z = state_->z;
  for (;;) {
    z.next_out = state_->buffer.data();
    z.avail_out = static_cast<uInt>(state_->buffer.size());
    int rc = deflate(&z, flush);
    if (rc == Z_STREAM_ERROR) throw Error("zlib failed while compressing");
    std::size_t have = state_->buffer.size() - z.avail_out;
    if (have) out_(state_->buffer.data(), have);
    if (flush == Z_FINISH ? rc == Z_STREAM_END : (z.avail_in == 0 && z.avail_out != 0)) break;
  }
}

void DeflateWriter::write(const void* data, std::size_t bytes) {
  if (state_->finished) throw Error("DeflateWriter::write after finish");
  const unsigned char* p = static_cast<const unsigned char*>(data);
  while (bytes > 0) {
    std::size_t n = std::min<std::size_t>(bytes, 1u << 30);
    state_->z.next_in = const_cast<unsigned char*>(p);
    state_->z.avail_in = static_cast<uInt>(n);
    pump(Z_NO_FLUSH);
    p += n;
    bytes -= n;
  }
}

void DeflateWriter::finish() {
  if (state_->finished) return;
  state_->z.next_in = Z_NULL;
  state_->z.avail_in = 0;
  pump(Z_FINISH);
  state_->finished = true;
}

}  // namespace ivorybill::io
