#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <zlib.h>

namespace ivorybill::fuzz {

namespace fs = std::filesystem;

namespace {

fs::path make_work_dir() {
  std::string pattern = (fs::temp_directory_path() / "ivorybill-fuzz-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) std::abort();
  return pattern;
}

void remove_work_dir() {
  std::error_code ignored;
  fs::remove_all(work_dir(), ignored);
}

std::string gzip(const std::string& data) {
  z_stream z{};
  // windowBits 15 + 16: a gzip header and trailer rather than zlib's.
  if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) std::abort();
  std::string out(deflateBound(&z, data.size()) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  if (deflate(&z, Z_FINISH) != Z_STREAM_END) std::abort();
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

}  // namespace

const fs::path& work_dir() {
  static const fs::path dir = [] {
    fs::path d = make_work_dir();
    std::atexit(remove_work_dir);
    return d;
  }();
  return dir;
}

void write_text_file(const fs::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) std::abort();  // the fuzzer's own folder must be writable
}

fs::path write_input(const std::string& name, const std::uint8_t* data, std::size_t size) {
  fs::path path = work_dir() / name;
  write_text_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  return path;
}

bool verbose() {
  static const bool on = std::getenv("IVORYBILL_FUZZ_VERBOSE") != nullptr;
  return on;
}

void report_handled(const Error& e) { std::fprintf(stderr, "handled: %s\n", e.what()); }

io::ReadOptions fuzz_read_options() {
  io::ReadOptions options;
  options.memory_limit_bytes = fuzz_memory_limit_bytes;
  return options;
}

void write_fixed_data_files() {
  static const bool written = [] {
    std::string voxels;
    for (int v = 0; v < 64; ++v) {
      const auto value = static_cast<std::int16_t>(v * 37 - 1000);
      voxels.push_back(static_cast<char>(value & 0xff));
      voxels.push_back(static_cast<char>((value >> 8) & 0xff));
    }
    write_text_file(work_dir() / "data.raw", voxels);
    write_text_file(work_dir() / "data.raw.gz", gzip(voxels));
    return true;
  }();
  (void)written;
}

}  // namespace ivorybill::fuzz
