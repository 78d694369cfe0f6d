#include "io/nrrd_writer.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/gzip.h"
#include "io/nrrd.h"

namespace ivorybill::io {
namespace {

// Voxel bytes handed to zlib (or to the file) per step.
constexpr std::size_t write_chunk_bytes = 4u << 20;

static_assert(std::endian::native == std::endian::little,
              "the NRRD writer writes host-order data as \"endian: little\"");

void check_options(const std::filesystem::path& path, const NrrdWriteOptions& o) {
  if (o.gzip && (o.gzip_level < 0 || o.gzip_level > 9))
    throw ConfigError(fmt::format("{}: gzip_level is {}; it must be between 0 and 9", path.string(), o.gzip_level));
  if (o.content.find('\n') != std::string::npos)
    throw ConfigError(fmt::format("{}: the NRRD content field must be one line", path.string()));
  for (const auto& [key, value] : o.key_values) {
    if (key.empty() || key.find(":=") != std::string::npos)
      throw ConfigError(fmt::format("{}: NRRD key \"{}\" is empty or contains \":=\"", path.string(), key));
  }
}

// Shortest text that reads back to the same double.
std::string num(double v) { return fmt::format("{}", v == 0.0 ? 0.0 : v); }

std::string header_text(const ImageGeometry& g, const char* type, bool multibyte, const NrrdWriteOptions& o) {
  std::string h = "NRRD0004\n";
  h += "# Complete NRRD file format specification at:\n# http://teem.sourceforge.net/nrrd/format.html\n";
  h += fmt::format("type: {}\n", type);
  h += "dimension: 3\n";
  h += "space: left-posterior-superior\n";
  h += fmt::format("sizes: {} {} {}\n", g.dims[0], g.dims[1], g.dims[2]);
  h += "space directions:";
  for (int a = 0; a < 3; ++a) {
    glm::dvec3 d = g.direction[a] * g.spacing[a];
    h += fmt::format(" ({},{},{})", num(d.x), num(d.y), num(d.z));
  }
  h += "\n";
  h += "kinds: domain domain domain\n";
  if (multibyte) h += "endian: little\n";
  h += fmt::format("encoding: {}\n", o.gzip ? "gzip" : "raw");
  h += fmt::format("space origin: ({},{},{})\n", num(g.origin.x), num(g.origin.y), num(g.origin.z));
  if (!o.content.empty()) h += fmt::format("content: {}\n", o.content);
  for (const auto& [key, value] : o.key_values) h += fmt::format("{}:={}\n", nrrd_escape(key), nrrd_escape(value));
  h += "\n";
  return h;
}

void write_any(const std::filesystem::path& path, const ImageGeometry& g, const void* voxels, std::size_t bytes,
               const char* type, bool multibyte, const NrrdWriteOptions& o) {
  check_options(path, o);
  if (static_cast<std::uint64_t>(g.voxel_count()) * (multibyte ? 2u : 1u) != bytes || g.voxel_count() <= 0)
    throw Error(fmt::format("{}: cannot write a NRRD whose voxel count ({}) does not match its dims {}×{}×{}",
                            path.string(), bytes, g.dims[0], g.dims[1], g.dims[2]));
  AtomicFileWriter file(path);
  file.write(header_text(g, type, multibyte, o));
  const auto* p = static_cast<const unsigned char*>(voxels);
  if (o.gzip) {
    DeflateWriter deflate([&file](const unsigned char* d, std::size_t n) { file.write(d, n); }, o.gzip_level);
    for (std::size_t done = 0; done < bytes; done += write_chunk_bytes)
      deflate.write(p + done, std::min(write_chunk_bytes, bytes - done));
    deflate.finish();
  } else {
    file.write(p, bytes);
  }
  file.commit();
}

}  // namespace

void write_nrrd(const std::filesystem::path& path, const Volume& volume, const NrrdWriteOptions& options) {
  write_any(path, volume.geometry, volume.voxels.data(), volume.voxels.size() * sizeof(std::int16_t), "short", true,
            options);
}

void write_nrrd(const std::filesystem::path& path, const LabelMap& labels, const NrrdWriteOptions& options) {
  write_any(path, labels.geometry, labels.voxels.data(), labels.voxels.size(), "uchar", false, options);
}

}  // namespace ivorybill::io
