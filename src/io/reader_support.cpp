#include "io/reader_support.h"

#include <algorithm>
#include <cctype>
#include <cstring>

#include <fmt/format.h>

#include "core/contained_path.h"
#include "core/error.h"
#include "core/memory.h"

namespace ivorybill::io {

VoxelSink::VoxelSink(std::uint64_t voxel_count, int bytes_per_voxel, Convert convert, ProgressCallback progress,
                     const std::filesystem::path& file)
    : voxel_count_(voxel_count),
      bpv_(bytes_per_voxel),
      convert_(std::move(convert)),
      progress_(std::move(progress)),
      task_(read_task(file)) {}

void VoxelSink::consume(const unsigned char* data, std::size_t bytes) {
  if (skip_ > 0) {
    std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(skip_, bytes));
    skip_ -= n;
    data += n;
    bytes -= n;
  }
  // A voxel split across two pieces (odd byte skip, zlib output boundaries) is completed first.
  while (partial_bytes_ > 0 && bytes > 0 && done_ < voxel_count_) {
    partial_[partial_bytes_++] = *data++;
    --bytes;
    if (partial_bytes_ == bpv_) {
      convert_(partial_, 1, static_cast<std::size_t>(done_));
      ++done_;
      partial_bytes_ = 0;
    }
  }
  std::uint64_t whole = std::min<std::uint64_t>(bytes / static_cast<std::size_t>(bpv_), voxel_count_ - done_);
  if (whole > 0) {
    convert_(data, static_cast<std::size_t>(whole), static_cast<std::size_t>(done_));
    done_ += whole;
    data += whole * static_cast<std::uint64_t>(bpv_);
    bytes -= static_cast<std::size_t>(whole * static_cast<std::uint64_t>(bpv_));
  }
  if (done_ < voxel_count_ && bytes > 0) {
    std::memcpy(partial_, data, bytes);  // bytes < bpv_ here
    partial_bytes_ = static_cast<int>(bytes);
  }
  // Report about every percent, not on every tiny piece.
  double fraction = voxel_count_ ? static_cast<double>(done_) / static_cast<double>(voxel_count_) : 1.0;
  if (fraction - last_report_ >= 0.01 || fraction == 1.0) {
    if (fraction != last_report_) report_progress(progress_, task_, fraction);
    last_report_ = fraction;
  }
}

VoxelSink::Convert hu_converter(Volume& volume, ScalarType type, bool swap_bytes, double slope, double intercept,
                                const std::filesystem::path& file) {
  // Stored int16 HU in host order, the common case for CT: a plain copy, several times faster than the
  // per-voxel conversion.
  if (type == ScalarType::int16 && !swap_bytes && slope == 1.0 && intercept == 0.0)
    return [&volume](const unsigned char* src, std::size_t count, std::size_t first) {
      std::memcpy(volume.voxels.data() + first, src, count * sizeof(std::int16_t));
    };
  return [&volume, type, swap_bytes, slope, intercept, file](const unsigned char* src, std::size_t count,
                                                             std::size_t first) {
    convert_to_hu(src, type, swap_bytes, count, slope, intercept, volume.voxels.data() + first, file, first);
  };
}

VoxelSink::Convert label_copier(LabelMap& labels) {
  return [&labels](const unsigned char* src, std::size_t count, std::size_t first) {
    std::memcpy(labels.voxels.data() + first, src, count);
  };
}

std::ifstream open_binary(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IOError(fmt::format("cannot open {}: {}", file.string(), std::strerror(errno)));
  return in;
}

std::uint64_t file_size_of(const std::filesystem::path& file) {
  std::error_code ec;
  auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) throw IOError(fmt::format("{} does not exist", file.string()));
  if (!std::filesystem::is_regular_file(status)) throw IOError(fmt::format("{} is not a regular file", file.string()));
  auto size = std::filesystem::file_size(file, ec);
  if (ec) throw IOError(fmt::format("cannot get the size of {}: {}", file.string(), ec.message()));
  return size;
}

void read_raw_into(std::istream& in, std::uint64_t bytes, VoxelSink& sink, const std::filesystem::path& file,
                   std::uint64_t data_offset) {
  std::vector<unsigned char> chunk(
      static_cast<std::size_t>(std::min<std::uint64_t>(read_chunk_bytes, std::max<std::uint64_t>(bytes, 1))));
  std::uint64_t done = 0;
  while (done < bytes) {
    std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(chunk.size(), bytes - done));
    in.read(reinterpret_cast<char*>(chunk.data()), static_cast<std::streamsize>(want));
    std::size_t got = static_cast<std::size_t>(in.gcount());
    if (in.bad()) throw IOError(fmt::format("cannot read {}", file.string()));
    if (got > 0) sink.consume(chunk.data(), got);
    done += got;
    if (got < want) break;
  }
  if (done < bytes)
    throw InvalidInputError(
        fmt::format("{}: file is truncated: expected {} bytes of voxel data from byte {} but found {}", file.string(),
                    bytes, data_offset, done));
}

void check_raw_data_size(const std::filesystem::path& file, std::uint64_t file_bytes, std::uint64_t data_offset,
                         std::uint64_t expected, std::uint64_t slice_bytes, const std::string& field,
                         std::vector<std::string>& warnings) {
  std::uint64_t available = file_bytes > data_offset ? file_bytes - data_offset : 0;
  if (file_bytes == 0) throw InvalidInputError(fmt::format("{}: file is empty (0 bytes)", file.string()));
  if (available < expected)
    throw InvalidInputError(fmt::format(
        "{}: file is truncated: {} declares {} bytes of voxel data from byte {} but the file holds {} (file size {})",
        file.string(), field, expected, data_offset, available, file_bytes));
  std::uint64_t extra = available - expected;
  if (extra == 0) return;
  if (extra >= slice_bytes)
    throw InvalidInputError(fmt::format(
        "{}: the file holds {} bytes of voxel data from byte {} but {} declares {}: {} extra bytes, at least one "
        "whole slice ({} bytes), so the header does not describe this data (check sizes and type)",
        file.string(), available, data_offset, field, expected, extra, slice_bytes));
  warnings.push_back(fmt::format("{}: {} bytes after the declared voxel data were ignored", file.string(), extra));
}

std::uint64_t streamed_read_peak_bytes(std::uint64_t voxel_count, int stored_bpv, bool compressed) {
  std::uint64_t result = voxel_count * 2;
  std::uint64_t chunk = std::min<std::uint64_t>(read_chunk_bytes, voxel_count * static_cast<std::uint64_t>(stored_bpv));
  // zlib: 1 MiB input, 4 MiB output and its ~256 kB window/state.
  std::uint64_t zlib = compressed ? (1u << 20) + (4u << 20) + (256u << 10) : 0;
  return result + chunk + zlib;
}

void apply_spacing_option(ImageGeometry& geometry, const ReadOptions& options) {
  if (options.spacing) geometry.spacing = *options.spacing;
}

void apply_rescale_options(VolumeHeader& header, const ReadOptions& options) {
  if (options.rescale_slope) header.rescale_slope = *options.rescale_slope;
  if (options.rescale_intercept) header.rescale_intercept = *options.rescale_intercept;
  keep_stored_values_if_asked(header, options);
}

int stored_value_offset(const std::string& scalar_type, const std::filesystem::path& file) {
  if (scalar_type == "uint16") return -32768;
  if (scalar_type == "int8" || scalar_type == "uint8" || scalar_type == "int16") return 0;
  throw ConfigError(
      fmt::format("{}: stored values of type {} do not fit int16 exactly; keeping stored values needs "
                  "integers of at most 16 bits",
                  file.string(), scalar_type));
}

void keep_stored_values_if_asked(VolumeHeader& header, const ReadOptions& options) {
  if (!options.keep_stored_values) return;
  header.rescale_slope = 1.0;
  header.rescale_intercept = stored_value_offset(header.scalar_type, header.path);
}

void check_read_memory(const VolumeHeader& header, const ReadOptions& options) {
  checked_voxel_bytes(header.path, "sizes", header.geometry.dims, header.bytes_per_voxel);
  std::uint64_t peak = streamed_read_peak_bytes(static_cast<std::uint64_t>(header.geometry.voxel_count()),
                                                header.bytes_per_voxel, header.compressed);
  try {
    check_memory_for(header.path, peak, options.memory_limit_bytes);
  } catch (const ResourceError& e) {
    // Say which declared sizes led to the number, so a wrong header is easy to spot.
    const auto& d = header.geometry.dims;
    throw ResourceError(fmt::format("{} (declared sizes {}×{}×{} of {}; the int16 result alone is {}{})", e.what(),
                                    d[0], d[1], d[2], header.scalar_type,
                                    format_bytes(static_cast<std::uint64_t>(header.geometry.voxel_count()) * 2),
                                    options.memory_limit_bytes ? "; limit from memory_limit_bytes" : ""));
  }
}

Volume allocate_volume(const ImageGeometry& geometry) {
  Volume v;
  v.geometry = geometry;
  v.voxels.resize(static_cast<std::size_t>(geometry.voxel_count()));
  return v;
}

std::string read_task(const std::filesystem::path& file) { return "read " + file.filename().string(); }

bool read_header_line(std::istream& in, std::string& line, const std::filesystem::path& file, std::size_t max_bytes) {
  line.clear();
  std::streambuf* buf = in.rdbuf();
  for (;;) {
    int c = buf->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return !line.empty();
    }
    if (c == '\n') break;
    if (line.size() >= max_bytes)
      throw InvalidInputError(
          fmt::format("{}: header line longer than {} bytes; this is not a text header (binary "
                      "data or a wrong file type?)",
                      file.string(), max_bytes));
    line.push_back(static_cast<char>(c));
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

double parse_double(const std::string& text, const std::filesystem::path& file, const std::string& field) {
  std::string t = trim(text);
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size())
    throw InvalidInputError(fmt::format("{}: {} is \"{}\", which is not a number", file.string(), field, t));
  return v;
}

std::int64_t parse_int(const std::string& text, const std::filesystem::path& file, const std::string& field) {
  std::string t = trim(text);
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size())
    throw InvalidInputError(fmt::format("{}: {} is \"{}\", which is not an integer", file.string(), field, t));
  return v;
}

std::vector<double> parse_doubles(const std::string& text, std::size_t count, const std::filesystem::path& file,
                                  const std::string& field) {
  std::vector<double> values;
  std::size_t pos = 0;
  while (true) {
    std::size_t b = text.find_first_not_of(" \t\r\n", pos);
    if (b == std::string::npos) break;
    std::size_t e = text.find_first_of(" \t\r\n", b);
    if (e == std::string::npos) e = text.size();
    values.push_back(parse_double(text.substr(b, e - b), file, field));
    pos = e;
  }
  if (values.size() != count)
    throw InvalidInputError(fmt::format("{}: {} is \"{}\": {} numbers, expected {}", file.string(), field, trim(text),
                                        values.size(), count));
  return values;
}

std::string to_lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::string trim(const std::string& text) {
  std::size_t b = text.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  std::size_t e = text.find_last_not_of(" \t\r\n");
  return text.substr(b, e - b + 1);
}

std::filesystem::path detached_data_file(const std::filesystem::path& header_file, const std::string& value,
                                         const std::string& field, bool allow_outside) {
  const std::filesystem::path given(value);
  const std::filesystem::path folder = header_file.parent_path();
  std::filesystem::path data = given.is_absolute() ? given : folder / given;
  if (allow_outside || lies_within(data, folder.empty() ? "." : folder)) return data;
  throw InvalidInputError(fmt::format(
      "{}: {} is \"{}\", which is {} (symlinks followed), outside the header's folder {}; a detached data file "
      "must lie in the header's folder or below it. Move the data beside the header, or set the load option "
      "allow_data_outside_header_folder: true if you trust this header",
      header_file.string(), field, value, resolved_path(data).string(),
      resolved_path(folder.empty() ? "." : folder).string()));
}

bool has_suffix(const std::filesystem::path& path, const std::string& suffix) {
  std::string name = to_lower(path.filename().string());
  std::string s = to_lower(suffix);
  return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
}

}  // namespace ivorybill::io
