// Reading a gzip NRRD (how 3D Slicer saves a scan): zlib streamed in pieces against libdeflate over the whole
// buffer, the two paths of src/io/gzip.h, on the same file, into a buffer already in memory; then read_nrrd
// itself, as the load stage calls it (allocating the result: on a virtual machine the first touch of 1 GB
// costs a second or more), by its whole-buffer path and by the streamed path it takes when a memory limit
// leaves no room for the compressed bytes. Prints one JSON object with the median seconds of each.
//
//   gzip_read_bench CT.nrrd [REPEATS]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "core/memory.h"
#include "io/gzip.h"
#include "io/nrrd.h"
#include "io/reader_support.h"

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ivorybill;
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s CT.nrrd [REPEATS]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path file = argv[1];
  const int repeats = argc == 3 ? std::max(1, std::stoi(argv[2])) : 3;
  const io::NrrdHeader h = io::parse_nrrd_header(file);
  if (h.encoding != io::NrrdEncoding::gzip || h.detached || h.byte_skip != 0) {
    std::fprintf(stderr, "%s: an attached gzip NRRD without byte skip is needed\n", file.c_str());
    return 2;
  }
  const std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * io::bytes_per_voxel(h.type);
  const std::uint64_t compressed = std::filesystem::file_size(file) - h.header_bytes;
  std::vector<unsigned char> out(stored);
  std::vector<double> zlib_s, libdeflate_s, read_s, read_streamed_s;
  io::InflateMethod method = io::InflateMethod::zlib;
  for (int r = 0; r < repeats; ++r) {
    double t = now();
    {
      std::ifstream in(file, std::ios::binary);
      in.seekg(static_cast<std::streamoff>(h.header_bytes));
      std::uint64_t at = 0;
      io::inflate_exactly(
          in, compressed, stored,
          [&](const unsigned char* d, std::size_t n) {
            std::copy(d, d + n, out.begin() + static_cast<std::ptrdiff_t>(at));
            at += n;
          },
          file, "bench");
    }
    zlib_s.push_back(now() - t);
    t = now();
    method = io::inflate_file_exactly(file, h.header_bytes, compressed, out.data(), stored, "bench");
    libdeflate_s.push_back(now() - t);
    t = now();
    const io::ReadResult read = io::read_nrrd(file);
    read_s.push_back(now() - t);
    t = now();
    io::ReadOptions streamed;  // room for the streamed read only (reader_support.h's estimate)
    streamed.memory_limit_bytes = io::streamed_read_peak_bytes(static_cast<std::uint64_t>(h.geometry.voxel_count()),
                                                               io::bytes_per_voxel(h.type), true) +
                                  (1u << 20);
    const io::ReadResult read_streamed = io::read_nrrd(file, streamed);
    read_streamed_s.push_back(now() - t);
  }
  std::printf(
      "{\"file\": \"%s\", \"stored_bytes\": %llu, \"compressed_bytes\": %llu, \"repeats\": %d, "
      "\"zlib_streamed_s\": %.3f, \"libdeflate_whole_s\": %.3f, \"whole_buffer_method\": \"%s\", "
      "\"read_nrrd_s\": %.3f, \"read_nrrd_streamed_s\": %.3f, \"speedup\": %.2f, \"read_speedup\": %.2f, "
      "\"peak_rss_bytes\": %llu}\n",
      file.c_str(), static_cast<unsigned long long>(stored), static_cast<unsigned long long>(compressed), repeats,
      median(zlib_s), median(libdeflate_s), method == io::InflateMethod::libdeflate ? "libdeflate" : "zlib",
      median(read_s), median(read_streamed_s), median(zlib_s) / median(libdeflate_s),
      median(read_streamed_s) / median(read_s), static_cast<unsigned long long>(peak_rss_bytes()));
  return 0;
}
