#include "io/tiff_stack.h"

#include <algorithm>
#include <cctype>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <tiffio.h>

#include "core/error.h"
#include "io/reader_support.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {
namespace {

namespace fs = std::filesystem;

// A pattern range ends at the first missing index; indices this far beyond it are probed too, so a lost
// slice in the middle of a stack is reported instead of silently ending the volume there.
constexpr int pattern_lookahead = 8;
constexpr std::int64_t max_slices = 65536;  // checked_voxel_bytes' per-axis limit

// libtiff reports through handlers; these collect the text per open file so failures become exceptions
// naming the file, and nothing reaches the console.
struct TiffMessages {
  std::string errors;
  std::string warnings;
};

int collect(std::string& into, const char* module, const char* format, va_list ap) {
  char buffer[1024];
  std::vsnprintf(buffer, sizeof buffer, format, ap);
  if (!into.empty()) into += "; ";
  if (module && *module) into += std::string(module) + ": ";
  into += buffer;
  return 1;  // handled: libtiff does not call the global (stderr) handler
}
int on_error(TIFF*, void* user, const char* module, const char* format, va_list ap) {
  return collect(static_cast<TiffMessages*>(user)->errors, module, format, ap);
}
int on_warning(TIFF*, void* user, const char* module, const char* format, va_list ap) {
  return collect(static_cast<TiffMessages*>(user)->warnings, module, format, ap);
}

// Messages libtiff sends without a file handle go to the global handlers; keep them off the console too.
void silence_global_tiff_handlers() {
  static const bool done = [] {
    TIFFSetErrorHandler(nullptr);
    TIFFSetWarningHandler(nullptr);
    return true;
  }();
  (void)done;
}

// One open TIFF file; closes itself.
class TiffFile {
 public:
  explicit TiffFile(const fs::path& path) : path_(path) {
    silence_global_tiff_handlers();
    TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
    TIFFOpenOptionsSetErrorHandlerExtR(options, on_error, &messages_);
    TIFFOpenOptionsSetWarningHandlerExtR(options, on_warning, &messages_);
    // "m": no memory mapping, so a file truncated while we read it gives an error, not SIGBUS.
    tif_ = TIFFOpenExt(path.string().c_str(), "rm", options);
    TIFFOpenOptionsFree(options);
    if (!tif_) fail("cannot be read as TIFF");
  }
  ~TiffFile() {
    if (tif_) TIFFClose(tif_);
  }
  TiffFile(const TiffFile&) = delete;
  TiffFile& operator=(const TiffFile&) = delete;

  TIFF* get() const { return tif_; }
  const fs::path& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const {
    std::string detail = messages_.errors.empty() ? std::string() : " (libtiff: " + messages_.errors + ")";
    throw InvalidInputError(fmt::format("{}: {}{}", path_.string(), what, detail));
  }

 private:
  fs::path path_;
  TiffMessages messages_;
  TIFF* tif_ = nullptr;
};

struct SliceFormat {
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 0, sample_format = SAMPLEFORMAT_UINT, samples = 1, photometric = PHOTOMETRIC_MINISBLACK;
  std::uint16_t compression = COMPRESSION_NONE;
  bool tiled = false;
  ScalarType type = ScalarType::uint16;

  std::string type_text() const { return fmt::format("{}-bit {}", bits, sample_format_name(sample_format)); }
  static std::string sample_format_name(std::uint16_t f) {
    switch (f) {
      case SAMPLEFORMAT_UINT:
        return "unsigned integer";
      case SAMPLEFORMAT_INT:
        return "signed integer";
      case SAMPLEFORMAT_IEEEFP:
        return "float";
      default:
        return fmt::format("SampleFormat {}", f);
    }
  }
};

std::string photometric_name(std::uint16_t p) {
  switch (p) {
    case PHOTOMETRIC_MINISWHITE:
      return "0 (MinIsWhite)";
    case PHOTOMETRIC_MINISBLACK:
      return "1 (MinIsBlack)";
    case PHOTOMETRIC_RGB:
      return "2 (RGB)";
    case PHOTOMETRIC_PALETTE:
      return "3 (Palette)";
    case PHOTOMETRIC_MASK:
      return "4 (Mask)";
    case PHOTOMETRIC_SEPARATED:
      return "5 (Separated/CMYK)";
    case PHOTOMETRIC_YCBCR:
      return "6 (YCbCr)";
    default:
      return std::to_string(p);
  }
}

// Reads and checks the first directory's layout, and that every strip/tile it declares lies in the file.
SliceFormat read_format(const TiffFile& file, std::uint64_t file_bytes) {
  TIFF* tif = file.get();
  SliceFormat f;
  if (!TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &f.width) || !TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &f.height))
    file.fail("ImageWidth (256) or ImageLength (257) is missing");
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &f.bits);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &f.samples);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &f.sample_format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &f.compression);
  if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &f.photometric)) f.photometric = PHOTOMETRIC_MINISBLACK;
  f.tiled = TIFFIsTiled(tif) != 0;

  if (f.samples != 1 || (f.photometric != PHOTOMETRIC_MINISBLACK && f.photometric != PHOTOMETRIC_MINISWHITE))
    file.fail(
        fmt::format("SamplesPerPixel {} and PhotometricInterpretation {}: only grayscale slices "
                    "(SamplesPerPixel 1, MinIsBlack or MinIsWhite) hold CT values — export the stack as "
                    "8/16-bit grayscale",
                    f.samples, photometric_name(f.photometric)));
  if (f.bits == 8 && f.sample_format == SAMPLEFORMAT_UINT)
    f.type = ScalarType::uint8;
  else if (f.bits == 8 && f.sample_format == SAMPLEFORMAT_INT)
    f.type = ScalarType::int8;
  else if (f.bits == 16 && f.sample_format == SAMPLEFORMAT_UINT)
    f.type = ScalarType::uint16;
  else if (f.bits == 16 && f.sample_format == SAMPLEFORMAT_INT)
    f.type = ScalarType::int16;
  else if (f.bits == 32 && f.sample_format == SAMPLEFORMAT_IEEEFP)
    f.type = ScalarType::float32;
  else
    file.fail(
        fmt::format("BitsPerSample {} with SampleFormat {} ({}) is not supported; accepted are 8- and 16-bit "
                    "unsigned or signed integers and 32-bit float",
                    f.bits, f.sample_format, SliceFormat::sample_format_name(f.sample_format)));
  if (!TIFFIsCODECConfigured(f.compression))
    file.fail(fmt::format("Compression {} is not supported by this libtiff", f.compression));
  if (f.width < 1 || f.height < 1 || f.width > max_slices || f.height > max_slices)
    file.fail(fmt::format("ImageWidth × ImageLength is {} × {}; each must be between 1 and {}", f.width, f.height,
                          max_slices));

  const std::uint32_t striles = f.tiled ? TIFFNumberOfTiles(tif) : TIFFNumberOfStrips(tif);
  if (striles == 0) file.fail(fmt::format("the file declares no {}", f.tiled ? "tiles" : "strips"));
  for (std::uint32_t s = 0; s < striles; ++s) {
    int err = 0;
    std::uint64_t offset = TIFFGetStrileOffsetWithErr(tif, s, &err);
    std::uint64_t count = err ? 0 : TIFFGetStrileByteCountWithErr(tif, s, &err);
    if (err) file.fail(fmt::format("the offset or byte count of {} {} cannot be read", f.tiled ? "tile" : "strip", s));
    if (offset > file_bytes || count > file_bytes - offset)
      file.fail(fmt::format("truncated file: {} {} declares bytes {} … {} ({} bytes) but the file has {} bytes",
                            f.tiled ? "tile" : "strip", s, offset, offset + count, count, file_bytes));
  }
  return f;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Natural order: runs of digits compare as numbers, so slice2 < slice10 and img_9 < img_10.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;  // equal up to zero padding: keep a total order
}

// A printf-style file pattern with exactly one integer conversion: %d, %4d, %04d (also i/u).
class FilePattern {
 public:
  explicit FilePattern(const fs::path& pattern) : pattern_(pattern) {
    const std::string s = pattern.string();
    int conversions = 0;
    for (std::size_t n = 0; n < s.size(); ++n) {
      if (s[n] != '%') {
        (conversions ? suffix_ : prefix_) += s[n];
        continue;
      }
      if (n + 1 < s.size() && s[n + 1] == '%') {
        (conversions ? suffix_ : prefix_) += '%';
        ++n;
        continue;
      }
      std::size_t m = n + 1;
      if (m < s.size() && s[m] == '0') {
        zero_pad_ = true;
        ++m;
      }
      while (m < s.size() && std::isdigit(static_cast<unsigned char>(s[m]))) width_ = width_ * 10 + (s[m++] - '0');
      if (m >= s.size() || (s[m] != 'd' && s[m] != 'i' && s[m] != 'u') || width_ > 20)
        throw ConfigError(
            fmt::format("{}: the file pattern may only hold an integer conversion such as %d or %04d "
                        "(and %% for a literal %); found '{}'",
                        s, s.substr(n, std::min<std::size_t>(m + 1, s.size()) - n)));
      ++conversions;
      n = m;
    }
    if (conversions != 1)
      throw ConfigError(
          fmt::format("{}: a TIFF file pattern needs exactly one %d-style conversion, found {}", s, conversions));
  }

  fs::path at(std::int64_t index) const {
    std::string number = std::to_string(index);
    if (number.size() < static_cast<std::size_t>(width_))
      number.insert(0, static_cast<std::size_t>(width_) - number.size(), zero_pad_ ? '0' : ' ');
    return fs::path(prefix_ + number + suffix_);
  }

  // The files from index 0 or 1 upward until the first missing index; `range` says which were found.
  std::vector<fs::path> files(std::string& range) const {
    std::error_code ec;
    std::int64_t first = fs::is_regular_file(at(0), ec) ? 0 : 1;
    if (!fs::is_regular_file(at(first), ec))
      throw InvalidInputError(fmt::format("{}: no file matches the pattern (tried {} and {})", pattern_.string(),
                                          at(0).string(), at(1).string()));
    std::vector<fs::path> files;
    std::int64_t index = first;
    for (; fs::is_regular_file(at(index), ec); ++index) {
      if (static_cast<std::int64_t>(files.size()) >= max_slices)
        throw InvalidInputError(fmt::format("{}: more than {} files match the pattern; at most {} slices are supported",
                                            pattern_.string(), max_slices, max_slices));
      files.push_back(at(index));
    }
    for (std::int64_t later = index + 1; later <= index + pattern_lookahead; ++later)
      if (fs::is_regular_file(at(later), ec))
        throw InvalidInputError(
            fmt::format("{}: missing slice: {} (index {}) does not exist but {} (index {}) does; "
                        "the stack found so far is indices {} … {}",
                        pattern_.string(), at(index).string(), index, at(later).string(), later, first, index - 1));
    range = fmt::format("indices {} … {} of {}", first, index - 1, pattern_.string());
    return files;
  }

 private:
  fs::path pattern_;
  std::string prefix_, suffix_;
  int width_ = 0;
  bool zero_pad_ = false;
};

// A folder's slices named by number (s_0001.tif ... s_0020.tif) must be numbered without a gap: stacked
// as they are, a lost file would join the slices either side as if they were neighbours, and every length
// along the stack would be wrong with nothing to show it. The number is the last run of digits of the file
// name; the check applies when every file has one and the names agree around it, since names of no common
// form (top.tif, bottom.tif) carry no order to check.
void check_numbering(const std::vector<fs::path>& sorted, const fs::path& folder) {
  if (sorted.size() < 2) return;
  std::string form;
  std::vector<std::int64_t> numbers;
  for (const auto& f : sorted) {
    const std::string name = f.filename().string();
    const std::size_t end = name.find_last_of("0123456789");
    if (end == std::string::npos) return;
    std::size_t begin = end;
    while (begin > 0 && std::isdigit(static_cast<unsigned char>(name[begin - 1]))) --begin;
    if (end + 1 - begin > 15) return;  // not a slice number
    const std::string this_form = lower(name.substr(0, begin)) + "#" + lower(name.substr(end + 1));
    if (numbers.empty()) form = this_form;
    if (this_form != form) return;
    numbers.push_back(std::stoll(name.substr(begin, end + 1 - begin)));
  }
  std::vector<std::string> missing;
  std::int64_t missing_count = 0;
  for (std::size_t n = 1; n < numbers.size(); ++n) {
    if (numbers[n] == numbers[n - 1])
      throw InvalidInputError(fmt::format("{}: {} and {} both carry slice number {}; keep one of them", folder.string(),
                                          sorted[n - 1].filename().string(), sorted[n].filename().string(),
                                          numbers[n]));
    for (std::int64_t m = numbers[n - 1] + 1; m < numbers[n]; ++m, ++missing_count)
      if (missing.size() < 10) missing.push_back(std::to_string(m));
  }
  if (missing_count == 0) return;
  std::string listed;
  for (const auto& m : missing) listed += (listed.empty() ? "" : ", ") + m;
  throw InvalidInputError(fmt::format(
      "{}: missing slice{} {}{} in the numbered series {} … {} ({} files); stacked without {}, the slices either "
      "side of a gap would be taken as neighbours and the geometry along the stack would be wrong. Restore the "
      "missing file{}, or move the slices on one side of the gap out of the folder",
      folder.string(), missing_count == 1 ? "" : "s", listed,
      missing_count > static_cast<std::int64_t>(missing.size()) ? fmt::format(" and {} more", missing_count - 10) : "",
      sorted.front().filename().string(), sorted.back().filename().string(), sorted.size(),
      missing_count == 1 ? "it" : "them", missing_count == 1 ? "" : "s"));
}

std::vector<fs::path> folder_files(const fs::path& folder, std::string& range) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw IOError(
        fmt::format("{}: no such folder (a TIFF stack is a folder of .tif files or a pattern such as "
                    "scan/slice_%04d.tif)",
                    folder.string()));
  std::vector<fs::path> files;
  fs::directory_iterator it(folder, ec);
  if (ec) throw IOError(fmt::format("{}: cannot list the folder: {}", folder.string(), ec.message()));
  for (const auto& entry : it) {
    const std::string name = entry.path().filename().string();
    const std::string ext = lower(entry.path().extension().string());
    // "._name.tif" are macOS resource forks, not slices.
    if (!entry.is_regular_file(ec) || name.starts_with(".") || (ext != ".tif" && ext != ".tiff")) continue;
    files.push_back(entry.path());
  }
  if (files.empty())
    throw InvalidInputError(fmt::format("{}: the folder holds no .tif or .tiff file", folder.string()));
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  if (files.size() > static_cast<std::size_t>(max_slices))
    throw InvalidInputError(
        fmt::format("{}: {} TIFF files; at most {} slices are supported", folder.string(), files.size(), max_slices));
  check_numbering(files, folder);
  range = fmt::format("{} … {} in {}", files.front().filename().string(), files.back().filename().string(),
                      folder.string());
  return files;
}

struct Stack {
  VolumeHeader header;
  SliceFormat format;
  std::vector<std::string> warnings;
};

Stack scan_stack(const fs::path& folder_or_pattern, const ReadOptions& options) {
  if (!options.spacing)
    throw ConfigError(fmt::format("{}: TIFF stacks carry no slice spacing: set load.spacing: [x, y, z] (mm)",
                                  folder_or_pattern.string()));
  std::string range;
  const bool is_pattern = folder_or_pattern.string().find('%') != std::string::npos;
  std::vector<fs::path> files =
      is_pattern ? FilePattern(folder_or_pattern).files(range) : folder_files(folder_or_pattern, range);

  Stack stack;
  VolumeHeader& h = stack.header;
  std::error_code ec;
  for (std::size_t k = 0; k < files.size(); ++k) {
    const fs::path& path = files[k];
    std::uint64_t bytes = fs::file_size(path, ec);
    if (ec) throw IOError(fmt::format("{}: cannot read the file size: {}", path.string(), ec.message()));
    if (bytes == 0)
      throw InvalidInputError(
          fmt::format("{}: the file is empty (0 bytes); re-export the slice or remove it", path.string()));
    TiffFile file(path);
    SliceFormat f = read_format(file, bytes);
    if (k == 0) {
      stack.format = f;
    } else if (f.width != stack.format.width || f.height != stack.format.height || f.type != stack.format.type) {
      throw InvalidInputError(
          fmt::format("{}: the slice is {} × {} {} but {} is {} × {} {}; all slices of a stack "
                      "must have the same width, height and sample type",
                      path.string(), f.width, f.height, f.type_text(), files.front().string(), stack.format.width,
                      stack.format.height, stack.format.type_text()));
    }
    h.compressed = h.compressed || f.compression != COMPRESSION_NONE;
    h.file_bytes += bytes;
    if (f.photometric == PHOTOMETRIC_MINISWHITE && stack.warnings.empty())
      stack.warnings.push_back(
          fmt::format("{}: PhotometricInterpretation is MinIsWhite; values are used as stored", path.string()));
  }

  const SliceFormat& f = stack.format;
  h.path = folder_or_pattern;
  h.format = VolumeFormat::tiff;
  h.geometry.dims = {f.width, f.height, static_cast<std::int64_t>(files.size())};
  h.geometry.spacing = *options.spacing;
  h.geometry.origin = glm::dvec3(0.0);
  h.geometry.direction = glm::dmat3(1.0);
  check_geometry(folder_or_pattern, h.geometry);
  h.scalar_type = to_string(f.type);
  h.bytes_per_voxel = bytes_per_voxel(f.type);
  checked_voxel_bytes(folder_or_pattern, "width × height × slices", h.geometry.dims, h.bytes_per_voxel);
  h.files = files;
  h.rescale_slope = options.rescale_slope.value_or(1.0);
  h.rescale_intercept = options.rescale_intercept.value_or(0.0);
  keep_stored_values_if_asked(h, options);
  h.description = fmt::format("TIFF stack of {} slices ({}), {} × {} {}{}", files.size(), range, f.width, f.height,
                              h.scalar_type, h.compressed ? ", compressed" : "");
  if (!options.rescale_slope && !options.rescale_intercept && !options.keep_stored_values)
    stack.warnings.push_back(
        fmt::format("{}: no load.rescale_slope / load.rescale_intercept given; TIFF values were "
                    "taken as HU",
                    folder_or_pattern.string()));
  stack.warnings.push_back(
      fmt::format("{}: TIFF stores no orientation; assumed direction identity (i, j, k along L, P, "
                  "S) and origin (0, 0, 0)",
                  folder_or_pattern.string()));
  return stack;
}

// Decodes the first directory of `file` into `dst` (width × height samples, host byte order).
void decode_slice(const TiffFile& file, const SliceFormat& f, std::vector<unsigned char>& dst,
                  std::vector<unsigned char>& tile) {
  TIFF* tif = file.get();
  const std::size_t bpv = static_cast<std::size_t>(bytes_per_voxel(f.type));
  const std::size_t row_bytes = static_cast<std::size_t>(f.width) * bpv;
  if (!f.tiled) {
    std::uint32_t rows_per_strip = f.height;
    TIFFGetFieldDefaulted(tif, TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
    rows_per_strip = std::clamp<std::uint32_t>(rows_per_strip, 1, f.height);
    const std::uint32_t strips = TIFFNumberOfStrips(tif);
    for (std::uint32_t s = 0; s < strips; ++s) {
      const std::uint64_t row0 = static_cast<std::uint64_t>(s) * rows_per_strip;
      if (row0 >= f.height) break;
      const std::size_t rows = static_cast<std::size_t>(std::min<std::uint64_t>(rows_per_strip, f.height - row0));
      const tmsize_t want = static_cast<tmsize_t>(rows * row_bytes);
      tmsize_t got = TIFFReadEncodedStrip(tif, s, dst.data() + row0 * row_bytes, want);
      if (got != want)
        file.fail(fmt::format("strip {} (rows {} … {}) decodes to {} bytes instead of {} (truncated or corrupt)", s,
                              row0, row0 + rows - 1, static_cast<long long>(got), static_cast<long long>(want)));
    }
    return;
  }
  std::uint32_t tw = 0, th = 0;
  TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tw);
  TIFFGetField(tif, TIFFTAG_TILELENGTH, &th);
  const std::uint64_t tile_bytes = TIFFTileSize64(tif);
  if (tw == 0 || th == 0 || tile_bytes != static_cast<std::uint64_t>(tw) * th * bpv)
    file.fail(fmt::format("TileWidth × TileLength {} × {} does not match the tile size {} bytes", tw, th, tile_bytes));
  tile.resize(static_cast<std::size_t>(tile_bytes));
  for (std::uint32_t y = 0; y < f.height; y += th) {
    for (std::uint32_t x = 0; x < f.width; x += tw) {
      tmsize_t got = TIFFReadTile(tif, tile.data(), x, y, 0, 0);
      if (got != static_cast<tmsize_t>(tile_bytes))
        file.fail(fmt::format("the tile at x {}, y {} decodes to {} bytes instead of {} (truncated or corrupt)", x, y,
                              static_cast<long long>(got), tile_bytes));
      const std::size_t cols = std::min<std::uint32_t>(tw, f.width - x);
      const std::size_t rows = std::min<std::uint32_t>(th, f.height - y);
      for (std::size_t r = 0; r < rows; ++r)
        std::memcpy(dst.data() + (y + r) * row_bytes + x * bpv, tile.data() + r * tw * bpv, cols * bpv);
    }
  }
}

}  // namespace

VolumeHeader read_tiff_stack_header(const fs::path& folder_or_pattern, const ReadOptions& options) {
  return scan_stack(folder_or_pattern, options).header;
}

ReadResult read_tiff_stack(const fs::path& folder_or_pattern, const ReadOptions& options,
                           const ProgressCallback& progress) {
  Stack stack = scan_stack(folder_or_pattern, options);
  const VolumeHeader& h = stack.header;
  const SliceFormat& f = stack.format;
  const std::size_t slice_voxels = static_cast<std::size_t>(f.width) * f.height;
  const std::size_t slice_bytes = slice_voxels * static_cast<std::size_t>(h.bytes_per_voxel);
  // Peak: the int16 volume, one decoded slice and one tile (at most a slice's size in practice).
  std::uint64_t peak = checked_voxel_bytes(folder_or_pattern, "width × height × slices", h.geometry.dims, 2) +
                       2 * static_cast<std::uint64_t>(slice_bytes);
  check_memory_for(folder_or_pattern, peak, options.memory_limit_bytes);

  ReadResult result;
  result.header = h;
  result.warnings = stack.warnings;
  result.volume.geometry = h.geometry;
  result.volume.voxels.resize(static_cast<std::size_t>(h.geometry.voxel_count()));
  std::vector<unsigned char> slice(slice_bytes), tile;
  const std::size_t n = h.files.size();
  for (std::size_t k = 0; k < n; ++k) {
    report_progress(progress, "read TIFF", static_cast<double>(k) / static_cast<double>(n));
    const fs::path& path = h.files[k];
    TiffFile file(path);
    std::error_code ec;
    // The header pass checked this file; check again in case it changed since.
    SliceFormat now = read_format(file, fs::file_size(path, ec));
    if (now.width != f.width || now.height != f.height || now.type != f.type || now.tiled != f.tiled)
      file.fail("the file changed while the stack was being read");
    decode_slice(file, now, slice, tile);
    convert_to_hu(slice.data(), f.type, false, slice_voxels, h.rescale_slope, h.rescale_intercept,
                  result.volume.voxels.data() + k * slice_voxels, path, k * slice_voxels);
  }
  report_progress(progress, "read TIFF", 1.0);
  return result;
}

}  // namespace ivorybill::io
