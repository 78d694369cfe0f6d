#include "io/dicom_series.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <gdcmImageReader.h>
#include <gdcmMediaStorage.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDs.h>

#include "core/error.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {
namespace {

namespace fs = std::filesystem;

// Two slices closer than this along the normal are the same slice (mm).
constexpr double duplicate_tolerance_mm = 1e-3;
// A gap this many times the median spacing or more means slices are missing (a gap of 2× is one slice).
constexpr double missing_slice_ratio = 1.5;
// Consecutive spacings may differ from the median by 1 % (scanner rounding of positions); the floor keeps
// a meaningful tolerance for positions written with few decimals.
constexpr double spacing_relative_tolerance = 0.01;
constexpr double spacing_absolute_floor_mm = 1e-3;

struct TagInfo {
  std::uint16_t group, element;
  const char* keyword;
};
constexpr TagInfo tag_series_uid{0x0020, 0x000E, "SeriesInstanceUID"};
constexpr TagInfo tag_series_description{0x0008, 0x103E, "SeriesDescription"};
constexpr TagInfo tag_modality{0x0008, 0x0060, "Modality"};
constexpr TagInfo tag_ipp{0x0020, 0x0032, "ImagePositionPatient"};
constexpr TagInfo tag_iop{0x0020, 0x0037, "ImageOrientationPatient"};
constexpr TagInfo tag_pixel_spacing{0x0028, 0x0030, "PixelSpacing"};
constexpr TagInfo tag_slice_thickness{0x0018, 0x0050, "SliceThickness"};
constexpr TagInfo tag_samples_per_pixel{0x0028, 0x0002, "SamplesPerPixel"};
constexpr TagInfo tag_photometric{0x0028, 0x0004, "PhotometricInterpretation"};
constexpr TagInfo tag_frames{0x0028, 0x0008, "NumberOfFrames"};
constexpr TagInfo tag_rows{0x0028, 0x0010, "Rows"};
constexpr TagInfo tag_columns{0x0028, 0x0011, "Columns"};
constexpr TagInfo tag_bits_allocated{0x0028, 0x0100, "BitsAllocated"};
constexpr TagInfo tag_bits_stored{0x0028, 0x0101, "BitsStored"};
constexpr TagInfo tag_pixel_representation{0x0028, 0x0103, "PixelRepresentation"};
constexpr TagInfo tag_rescale_intercept{0x0028, 0x1052, "RescaleIntercept"};
constexpr TagInfo tag_rescale_slope{0x0028, 0x1053, "RescaleSlope"};

std::string field_name(const TagInfo& t) { return fmt::format("{} ({:04X},{:04X})", t.keyword, t.group, t.element); }

// GDCM reports through gdcm::Trace on stderr; every failure here becomes an exception instead.
void silence_gdcm() {
  static const bool done = [] {
    gdcm::Trace::DebugOff();
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    return true;
  }();
  (void)done;
}

std::string trim(std::string s) {
  // DICOM pads strings with spaces and UIDs with NUL to an even length.
  auto is_pad = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && is_pad(s.back())) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && is_pad(s[b])) ++b;
  return s.substr(b);
}

std::string fmt_vec(const glm::dvec3& v) { return fmt::format("({:.4f}, {:.4f}, {:.4f})", v.x, v.y, v.z); }

// Header values of one file: strings through gdcm::StringFilter, which handles binary VRs and byte order.
class TagReader {
 public:
  TagReader(const fs::path& file, const gdcm::File& f) : file_(file) {
    filter_.SetFile(f);
    ds_ = &f.GetDataSet();
  }

  bool has(const TagInfo& t) const {
    gdcm::Tag tag(t.group, t.element);
    return ds_->FindDataElement(tag) && !ds_->GetDataElement(tag).IsEmpty();
  }
  std::string text(const TagInfo& t) const {
    if (!has(t)) return {};
    return trim(filter_.ToString(gdcm::Tag(t.group, t.element)));
  }
  std::vector<double> numbers(const TagInfo& t, std::size_t expected) const {
    std::string s = text(t);
    std::vector<double> values;
    std::size_t start = 0;
    while (start <= s.size()) {
      std::size_t end = s.find('\\', start);
      if (end == std::string::npos) end = s.size();
      std::string item = trim(s.substr(start, end - start));
      double v = 0;
      const char* first = item.data();
      if (!item.empty() && item[0] == '+') ++first;  // DS allows a leading '+', from_chars does not
      auto [ptr, ec] = std::from_chars(first, item.data() + item.size(), v);
      if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() || !std::isfinite(v))
        throw InvalidInputError(fmt::format("{}: {} is '{}'; expected {} number(s) separated by '\\'", file_.string(),
                                            field_name(t), s, expected));
      values.push_back(v);
      start = end + 1;
    }
    if (values.size() != expected)
      throw InvalidInputError(fmt::format("{}: {} is '{}' ({} values); expected {} values", file_.string(),
                                          field_name(t), s, values.size(), expected));
    return values;
  }
  double number(const TagInfo& t, double fallback) const { return has(t) ? numbers(t, 1)[0] : fallback; }
  // A required unsigned integer (US or IS) within [lo, hi].
  long integer(const TagInfo& t, long lo, long hi, std::optional<long> fallback = std::nullopt) const {
    if (!has(t)) {
      if (fallback) return *fallback;
      throw InvalidInputError(
          fmt::format("{}: {} is missing; it is required for an image slice", file_.string(), field_name(t)));
    }
    double v = numbers(t, 1)[0];
    if (v != std::floor(v) || v < lo || v > hi)
      throw InvalidInputError(
          fmt::format("{}: {} is {}; expected an integer between {} and {}", file_.string(), field_name(t), v, lo, hi));
    return static_cast<long>(v);
  }

 private:
  fs::path file_;
  gdcm::StringFilter filter_;
  const gdcm::DataSet* ds_ = nullptr;
};

struct Slice {
  fs::path file;
  std::string series_uid, description, modality, transfer_syntax;
  glm::dvec3 ipp{0.0};
  glm::dvec3 row_dir{1, 0, 0}, col_dir{0, 1, 0};  // IOP: direction of increasing column / row index
  double row_spacing = 1, col_spacing = 1;        // PixelSpacing[0] (between rows), [1] (between columns)
  double slice_thickness = 0;
  long rows = 0, cols = 0, bits_allocated = 0, bits_stored = 0, pixel_representation = 0;
  double slope = 1, intercept = 0;
  bool compressed = false;
  std::uint64_t file_bytes = 0;
  double position = 0;  // dot(ipp, normal), mm
};

struct Series {
  std::vector<Slice> slices;  // sorted along the normal
  VolumeHeader header;
  ScalarType type = ScalarType::int16;
  std::vector<std::string> warnings;
};

bool has_dicom_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  // Files without extension (IM0001, README) are common in both roles, so only these names are held to it.
  return ext == ".dcm" || ext == ".dicom" || ext == ".ima";
}

// True for a file with the 128-byte preamble and "DICM". Files without it are not taken as DICOM (they
// may be anything: notes, thumbnails); but an empty or mangled file named like a slice is reported, since
// it is almost always a broken copy that would otherwise show up as a confusing "missing slice".
bool is_dicom_file(const fs::path& p, std::uint64_t size) {
  char magic[4] = {0, 0, 0, 0};
  if (size >= 132) {
    std::ifstream in(p, std::ios::binary);
    if (!in) throw IOError(fmt::format("{}: cannot open for reading", p.string()));
    in.seekg(128);
    in.read(magic, 4);
    if (in && std::memcmp(magic, "DICM", 4) == 0) return true;
  }
  if (!has_dicom_extension(p)) return false;
  if (size == 0)
    throw InvalidInputError(
        fmt::format("{}: the file is empty (0 bytes); a DICOM file holds at least a 128-byte "
                    "preamble and the magic 'DICM' — re-copy the slice or remove it",
                    p.string()));
  if (size < 132)
    throw InvalidInputError(
        fmt::format("{}: the file is {} bytes, shorter than the 132 bytes of a DICOM preamble and "
                    "'DICM' magic (truncated?)",
                    p.string(), size));
  std::string found;
  for (char c : magic)
    found += (c >= 32 && c < 127) ? fmt::format("{}", c) : fmt::format("\\x{:02x}", (unsigned char)c);
  throw InvalidInputError(
      fmt::format("{}: wrong magic: bytes 128-131 are '{}', a DICOM file has 'DICM' there (files "
                  "named .dcm/.dicom/.ima must be DICOM Part 10 files)",
                  p.string(), found));
}

// GDCM, as Debian builds it, stops the process on an assertion when a file ends inside a data element, so
// the element structure is walked here first, without GDCM, and a file cut short becomes an error message.
// Only lengths are checked, not values; encodings the walker does not follow are left to GDCM.
struct ElementLayout {
  bool validated = false;       // false: deflated data set or an unexpected layout, left to GDCM
  bool has_pixel_data = false;  // top-level Pixel Data (7FE0,0010) found
  std::uint64_t pixel_value_offset = 0;
  std::uint32_t pixel_length = 0;  // 0xFFFFFFFF: encapsulated (compressed) fragments
};

class ElementWalker {
 public:
  ElementWalker(const fs::path& file, std::uint64_t size) : file_(file), in_(file, std::ios::binary), size_(size) {
    if (!in_) throw IOError(fmt::format("{}: cannot open for reading", file.string()));
  }

  ElementLayout walk() {
    ElementLayout layout;
    // File meta information: group 0002, always explicit VR little endian, right after "DICM".
    std::uint64_t off = 132;
    std::string transfer_syntax;
    const Encoding meta{true, false};
    std::optional<std::uint16_t> previous_element;
    while (off + 2 <= size_ && peek_group(off) == 0x0002) {
      Header h;
      try {
        h = header_at(off, meta);
      } catch (const NotWalkable& e) {
        // GDCM stops the process on an assertion ("Should not happen") for such a file meta element.
        broken(fmt::format("the file meta information element at byte {} has no valid VR (bytes 0x{:02X} 0x{:02X})",
                           off, e.vr[0], e.vr[1]));
      }
      check_fits(h);
      // PS3.5 7.1: a data set's elements come in ascending tag order. A file meta group that starts over (a
      // second "DICM" and group 0002 inside the first) made GDCM fail an assertion that ends the process.
      if (previous_element && h.element <= *previous_element)
        broken(
            fmt::format("the file meta information element (0002,{:04X}) at byte {} follows (0002,{:04X}); "
                        "DICOM orders elements by ascending tag",
                        h.element, off, *previous_element));
      previous_element = h.element;
      if (h.element == 0x0010) {
        transfer_syntax.resize(h.length);
        read_at(h.value_offset, transfer_syntax.data(), h.length);
        transfer_syntax = trim(transfer_syntax);
      }
      off = h.value_offset + h.length;
    }
    // PS3.10 7.1: the file meta information, with its Transfer Syntax UID (type 1), follows "DICM". Without it
    // GDCM guesses the encoding, and guessed big endian a file's garbage gave a length of 2.5 GB that it
    // allocated (found by fuzz_dicom).
    if (!previous_element)
      broken(fmt::format("no file meta information after 'DICM': group 0002 expected at byte 132, found group {:04X}",
                         off + 2 <= size_ ? peek_group(off) : 0));
    if (transfer_syntax.empty())
      broken("the file meta information has no Transfer Syntax UID (0002,0010), which DICOM requires");
    if (off >= size_) broken("the file ends after the file meta information; it holds no data set");
    if (transfer_syntax == "1.2.840.10008.1.2.1.99") return layout;  // deflated: the walker cannot follow
    Encoding enc{transfer_syntax != "1.2.840.10008.1.2", transfer_syntax == "1.2.840.10008.1.2.2"};
    try {
      walk_elements(off, size_, false, enc, 0, &layout);
    } catch (const NotWalkable& e) {
      // A data set written implicit although its transfer syntax says explicit is read by GDCM; one that is
      // neither is corrupt, and left to GDCM it may allocate what garbage lengths declare (gigabytes).
      layout = ElementLayout{};
      try {
        walk_elements(off, size_, false, Encoding{false, enc.big_endian}, 0, &layout);
      } catch (const InvalidInputError& implicit) {
        const std::string why = implicit.what();
        const std::size_t after_file = why.find("): ");  // past "<file>: truncated or corrupt ... (N bytes)"
        broken(fmt::format(
            "the data element at byte {} has no valid VR (bytes 0x{:02X} 0x{:02X}), and read as "
            "implicit VR the data set is not valid either ({})",
            e.vr_offset - 4, e.vr[0], e.vr[1], after_file == std::string::npos ? why : why.substr(after_file + 3)));
      }
      // Garbage can be a valid implicit data set by chance (one element whose length reaches the file's end), and
      // GDCM, reading it as explicit, allocated 841 MB for it (found by fuzz_dicom): only an image, whose Pixel
      // Data the implicit walk reaches, is taken as written implicit.
      if (!layout.has_pixel_data)
        broken(
            fmt::format("the data element at byte {} has no valid VR (bytes 0x{:02X} 0x{:02X}), and read as "
                        "implicit VR the data set holds no Pixel Data (7FE0,0010)",
                        e.vr_offset - 4, e.vr[0], e.vr[1]));
    }
    layout.validated = true;
    return layout;
  }

 private:
  struct NotWalkable {
    std::uint64_t vr_offset = 0;  // an explicit VR that is no DICOM VR: where, and its bytes
    unsigned char vr[2]{};
  };
  struct Encoding {
    bool explicit_vr;
    bool big_endian;
  };
  struct Header {
    std::uint64_t offset = 0;
    std::uint16_t group = 0, element = 0;
    std::string vr;
    std::uint32_t length = 0;
    std::uint64_t value_offset = 0;
  };
  static constexpr std::uint32_t undefined_length = 0xFFFFFFFFu;
  static constexpr int max_depth = 32;

  [[noreturn]] void broken(const std::string& what) const {
    throw InvalidInputError(
        fmt::format("{}: truncated or corrupt DICOM file ({} bytes): {}", file_.string(), size_, what));
  }
  void read_at(std::uint64_t off, void* dst, std::size_t n) {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(off));
    in_.read(static_cast<char*>(dst), static_cast<std::streamsize>(n));
    if (!in_) throw IOError(fmt::format("{}: read error at byte {}", file_.string(), off));
  }
  static std::uint32_t get(const unsigned char* p, int bytes, bool big) {
    std::uint32_t v = 0;
    for (int n = 0; n < bytes; ++n) v |= static_cast<std::uint32_t>(p[big ? bytes - 1 - n : n]) << (8 * n);
    return v;
  }
  std::uint16_t peek_group(std::uint64_t off) {
    unsigned char b[2];
    read_at(off, b, 2);
    return static_cast<std::uint16_t>(get(b, 2, false));
  }
  // The value representations of PS3.5 6.2 (2023). GDCM stops the process on an assertion for any other in the
  // file meta information.
  static bool is_vr(unsigned char a, unsigned char b) {
    static const char* const vrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT",
                                      "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST",
                                      "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    return std::any_of(std::begin(vrs), std::end(vrs), [&](const char* v) { return v[0] == a && v[1] == b; });
  }
  static bool long_form(const std::string& vr) {
    static const char* const vrs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
    return std::any_of(std::begin(vrs), std::end(vrs), [&](const char* v) { return vr == v; });
  }
  Header header_at(std::uint64_t off, const Encoding& enc) {
    if (off + 8 > size_)
      broken(fmt::format("the file ends at byte {} inside the header of the data element at byte {}", size_, off));
    unsigned char b[12];
    read_at(off, b, 8);
    Header h;
    h.offset = off;
    h.group = static_cast<std::uint16_t>(get(b, 2, enc.big_endian));
    h.element = static_cast<std::uint16_t>(get(b + 2, 2, enc.big_endian));
    h.value_offset = off + 8;
    if (h.group == 0xFFFE || !enc.explicit_vr) {  // items and delimiters never carry a VR
      h.length = get(b + 4, 4, enc.big_endian);
      return h;
    }
    if (!is_vr(b[4], b[5])) throw NotWalkable{off + 4, {b[4], b[5]}};
    h.vr = {static_cast<char>(b[4]), static_cast<char>(b[5])};
    if (!long_form(h.vr)) {
      h.length = get(b + 6, 2, enc.big_endian);
      return h;
    }
    if (off + 12 > size_)
      broken(fmt::format("the file ends at byte {} inside the header of the data element at byte {}", size_, off));
    read_at(off + 8, b + 8, 4);
    h.length = get(b + 8, 4, enc.big_endian);
    h.value_offset = off + 12;
    return h;
  }
  void check_fits(const Header& h) const {
    if (h.value_offset + h.length > size_) {
      if (h.group == 0x7FE0 && h.element == 0x0010)
        broken(
            fmt::format("truncated pixel data: Pixel Data (7FE0,0010) declares {} bytes from byte {}, so the file "
                        "needs {} bytes",
                        h.length, h.value_offset, h.value_offset + h.length));
      broken(
          fmt::format("data element ({:04X},{:04X}) at byte {} declares {} bytes of value, but the file ends at "
                      "byte {}",
                      h.group, h.element, h.offset, h.length, size_));
    }
  }
  // The image elements GDCM reads as typed attributes (geometry, pixel format, rescale) must carry their VR of
  // PS3.6 (or UN): GDCM stops the process on an assertion when one does not, e.g. an Image Position (Patient)
  // written as DT (found by fuzz_dicom).
  void check_image_vr(const Header& h) const {
    if (h.vr.empty() || h.vr == "UN") return;  // implicit VR, or explicitly unknown
    struct Expected {
      std::uint16_t group, element;
      const char* vr;
      const char* keyword;
    };
    static constexpr Expected expected[] = {
        {0x0018, 0x0050, "DS", "SliceThickness"},
        {0x0018, 0x0088, "DS", "SpacingBetweenSlices"},
        {0x0020, 0x0013, "IS", "InstanceNumber"},
        {0x0020, 0x0032, "DS", "ImagePositionPatient"},
        {0x0020, 0x0037, "DS", "ImageOrientationPatient"},
        {0x0028, 0x0002, "US", "SamplesPerPixel"},
        {0x0028, 0x0004, "CS", "PhotometricInterpretation"},
        {0x0028, 0x0006, "US", "PlanarConfiguration"},
        {0x0028, 0x0008, "IS", "NumberOfFrames"},
        {0x0028, 0x0010, "US", "Rows"},
        {0x0028, 0x0011, "US", "Columns"},
        {0x0028, 0x0030, "DS", "PixelSpacing"},
        {0x0028, 0x0100, "US", "BitsAllocated"},
        {0x0028, 0x0101, "US", "BitsStored"},
        {0x0028, 0x0102, "US", "HighBit"},
        {0x0028, 0x0103, "US", "PixelRepresentation"},
        {0x0028, 0x1052, "DS", "RescaleIntercept"},
        {0x0028, 0x1053, "DS", "RescaleSlope"},
    };
    for (const Expected& e : expected)
      if (h.group == e.group && h.element == e.element && h.vr != e.vr)
        broken(fmt::format("{} ({:04X},{:04X}) at byte {} has VR {}; DICOM gives it VR {}", e.keyword, e.group,
                           e.element, h.offset, h.vr, e.vr));
  }
  // Elements from `off` up to `end`, or up to an item delimiter when `until_delimiter`. Returns the offset
  // after the last element (after the delimiter).
  std::uint64_t walk_elements(std::uint64_t off, std::uint64_t end, bool until_delimiter, const Encoding& enc,
                              int depth, ElementLayout* top) {
    if (depth > max_depth) broken(fmt::format("sequences nested deeper than {} levels", max_depth));
    while (true) {
      if (!until_delimiter && off == end) return off;
      if (!until_delimiter && off > end) broken(fmt::format("a data element overruns its item ending at byte {}", end));
      Header h = header_at(off, enc);
      // PS3.5 7.1: groups 0001, 0003, 0005, 0007 and FFFF shall not be used; GDCM, given one, may go on to
      // allocate a length read from the wrong bytes.
      if (h.group == 0xFFFF || h.group == 0x0001 || h.group == 0x0003 || h.group == 0x0005 || h.group == 0x0007)
        broken(fmt::format("data element ({:04X},{:04X}) at byte {} is in group {:04X}, which DICOM reserves", h.group,
                           h.element, h.offset, h.group));
      if (h.group == 0xFFFE) {
        if (until_delimiter && h.element == 0xE00D) return h.value_offset;
        // An item tag outside a sequence is corrupt: left to GDCM, the bytes after one were read as a length of
        // 673 MB and allocated (found by fuzz_dicom).
        broken(fmt::format("item tag (FFFE,{:04X}) at byte {} outside a sequence", h.element, h.offset));
      }
      check_image_vr(h);
      const bool pixel_data = top && h.group == 0x7FE0 && h.element == 0x0010;
      if (pixel_data) {
        top->has_pixel_data = true;
        top->pixel_value_offset = h.value_offset;
        top->pixel_length = h.length;
      }
      if (h.length == undefined_length) {
        if (pixel_data) {
          off = walk_items(h.value_offset, 0, true, enc, depth + 1, true);
        } else {
          // CP-246: a UN element of undefined length holds implicit VR little endian items.
          Encoding inner = (enc.explicit_vr && h.vr == "UN") ? Encoding{false, false} : enc;
          off = walk_items(h.value_offset, 0, true, inner, depth + 1, false);
        }
        continue;
      }
      check_fits(h);
      if (enc.explicit_vr && h.vr == "SQ")
        walk_items(h.value_offset, h.value_offset + h.length, false, enc, depth + 1, false);
      off = h.value_offset + h.length;
    }
  }
  // The items of a sequence (or the fragments of encapsulated pixel data).
  std::uint64_t walk_items(std::uint64_t off, std::uint64_t end, bool until_delimiter, const Encoding& enc, int depth,
                           bool fragments) {
    if (depth > max_depth) broken(fmt::format("sequences nested deeper than {} levels", max_depth));
    while (true) {
      if (!until_delimiter && off == end) return off;
      if (!until_delimiter && off > end) broken(fmt::format("an item overruns its sequence ending at byte {}", end));
      Header h = header_at(off, Encoding{false, enc.big_endian});
      if (h.group == 0xFFFE && h.element == 0xE0DD && until_delimiter) return h.value_offset;
      if (h.group != 0xFFFE || h.element != 0xE000)
        broken(fmt::format("expected an item (FFFE,E000) at byte {}, found ({:04X},{:04X})", off, h.group, h.element));
      if (h.length == undefined_length) {
        if (fragments) broken(fmt::format("a pixel data fragment at byte {} has undefined length", off));
        off = walk_elements(h.value_offset, 0, true, enc, depth, nullptr);
        continue;
      }
      check_fits(h);
      if (!fragments) walk_elements(h.value_offset, h.value_offset + h.length, false, enc, depth, nullptr);
      off = h.value_offset + h.length;
    }
  }

  fs::path file_;
  std::ifstream in_;
  std::uint64_t size_;
};

// Reads one file's header (up to the Pixel Data element, whose value is not read). Returns nothing for
// DICOM objects that are not images (DICOMDIR, reports, presentation states).
std::optional<Slice> read_slice_header(const fs::path& file, std::uint64_t size) {
  const ElementLayout layout = ElementWalker(file, size).walk();
  const gdcm::Tag pixel_data(0x7FE0, 0x0010);
  gdcm::Reader reader;
  reader.SetFileName(file.string().c_str());
  if (!reader.ReadUpToTag(pixel_data, {pixel_data}))
    throw InvalidInputError(
        fmt::format("{}: the DICOM header cannot be parsed (truncated or corrupt data element "
                    "before Pixel Data (7FE0,0010))",
                    file.string()));
  TagReader tags(file, reader.GetFile());
  if (!tags.has(tag_rows) && !tags.has(tag_columns)) {
    // An image SOP class without Rows/Columns is a file cut short, not a DICOMDIR or report to skip.
    gdcm::MediaStorage ms;
    if (ms.SetFromFile(reader.GetFile()) && gdcm::MediaStorage::IsImage(ms))
      throw InvalidInputError(fmt::format(
          "{}: {} and {} are missing from an image file (SOP class {}); the file is "
          "truncated or corrupt",
          file.string(), field_name(tag_rows), field_name(tag_columns), ms.GetString() ? ms.GetString() : "?"));
    return std::nullopt;
  }

  Slice s;
  s.file = file;
  s.file_bytes = size;
  s.series_uid = tags.text(tag_series_uid);
  s.description = tags.text(tag_series_description);
  s.modality = tags.text(tag_modality);
  const gdcm::TransferSyntax& ts = reader.GetFile().GetHeader().GetDataSetTransferSyntax();
  s.transfer_syntax = ts.GetString() ? ts.GetString() : "?";
  s.compressed = ts.IsEncapsulated() || ts == gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian;

  long frames = tags.integer(tag_frames, 0, 1L << 30, 1L);
  if (frames > 1)
    throw InvalidInputError(
        fmt::format("{}: {} is {}; multi-frame DICOM files are not supported — export the series "
                    "as one file per slice",
                    file.string(), field_name(tag_frames), frames));
  long samples = tags.integer(tag_samples_per_pixel, 1, 4, 1L);
  std::string photometric = tags.text(tag_photometric);
  if (samples != 1 || (!photometric.empty() && photometric != "MONOCHROME1" && photometric != "MONOCHROME2"))
    throw InvalidInputError(fmt::format(
        "{}: {} is {} and {} is '{}'; only grayscale slices (1 sample, MONOCHROME1/2) "
        "hold CT values",
        file.string(), field_name(tag_samples_per_pixel), samples, field_name(tag_photometric), photometric));
  s.rows = tags.integer(tag_rows, 1, 65536);
  s.cols = tags.integer(tag_columns, 1, 65536);
  s.bits_allocated = tags.integer(tag_bits_allocated, 1, 64);
  if (s.bits_allocated != 8 && s.bits_allocated != 16 && s.bits_allocated != 32)
    throw InvalidInputError(fmt::format("{}: {} is {}; supported are 8, 16 and 32", file.string(),
                                        field_name(tag_bits_allocated), s.bits_allocated));
  s.bits_stored = tags.integer(tag_bits_stored, 1, s.bits_allocated, s.bits_allocated);
  s.pixel_representation = tags.integer(tag_pixel_representation, 0, 1);
  s.slope = tags.number(tag_rescale_slope, 1.0);
  s.intercept = tags.number(tag_rescale_intercept, 0.0);
  if (s.slope == 0)
    throw InvalidInputError(
        fmt::format("{}: {} is 0; it must be non-zero", file.string(), field_name(tag_rescale_slope)));

  if (!tags.has(tag_ipp) || !tags.has(tag_iop))
    throw InvalidInputError(fmt::format("{}: {} or {} is missing; both are needed to place and sort the slices",
                                        file.string(), field_name(tag_ipp), field_name(tag_iop)));
  auto ipp = tags.numbers(tag_ipp, 3);
  s.ipp = {ipp[0], ipp[1], ipp[2]};
  auto iop = tags.numbers(tag_iop, 6);
  glm::dvec3 row{iop[0], iop[1], iop[2]}, col{iop[3], iop[4], iop[5]};
  double lr = glm::length(row), lc = glm::length(col);
  if (std::abs(lr - 1) > 1e-2 || std::abs(lc - 1) > 1e-2 || std::abs(glm::dot(row, col)) > 1e-2)
    throw InvalidInputError(fmt::format("{}: {} is '{}'; row and column directions must be orthogonal unit vectors",
                                        file.string(), field_name(tag_iop), tags.text(tag_iop)));
  // Positions are often written with 6 decimals; renormalise so the direction matrix is orthonormal.
  s.row_dir = row / lr;
  s.col_dir = glm::normalize(col - glm::dot(col, s.row_dir) * s.row_dir);

  if (tags.has(tag_pixel_spacing)) {
    auto ps = tags.numbers(tag_pixel_spacing, 2);
    s.row_spacing = ps[0];
    s.col_spacing = ps[1];
    if (!(ps[0] > 0) || !(ps[1] > 0))
      throw InvalidInputError(fmt::format("{}: {} is '{}'; both spacings must be > 0 mm", file.string(),
                                          field_name(tag_pixel_spacing), tags.text(tag_pixel_spacing)));
  } else {
    throw InvalidInputError(fmt::format("{}: {} is missing; the in-plane spacing (mm) is required", file.string(),
                                        field_name(tag_pixel_spacing)));
  }
  s.slice_thickness = tags.number(tag_slice_thickness, 0.0);

  // Declared size against the file (the structure itself was checked by the walker).
  if (layout.validated) {
    if (!layout.has_pixel_data)
      throw InvalidInputError(fmt::format("{}: Pixel Data (7FE0,0010) is missing (truncated file?)", file.string()));
    const std::uint64_t pixel_bytes = static_cast<std::uint64_t>(s.rows) * static_cast<std::uint64_t>(s.cols) *
                                      static_cast<std::uint64_t>(s.bits_allocated / 8);
    // The transfer syntax decides how GDCM decodes Pixel Data, so one that disagrees with the element (a
    // compressed syntax over plain pixels, as an editor that changed the header alone leaves it, or a plain
    // syntax over compressed fragments) would be decoded as what it is not, or rejected by GDCM with no reason.
    const bool fragments = layout.pixel_length == 0xFFFFFFFFu;
    if (fragments != ts.IsEncapsulated()) {
      gdcm::UIDs uid;
      const char* name = uid.SetFromUID(s.transfer_syntax.c_str()) ? uid.GetName() : nullptr;
      throw InvalidInputError(
          fragments ? fmt::format("{}: Transfer Syntax UID (0002,0010) is {} ({}), an uncompressed syntax, but Pixel "
                                  "Data (7FE0,0010) holds compressed (encapsulated) fragments; the header disagrees "
                                  "with the pixel data. Re-export the slice, or rewrite it with a tool that reads "
                                  "the fragments (gdcmconv --raw, dcmdjpeg)",
                                  file.string(), s.transfer_syntax, name ? name : "unknown")
                    : fmt::format("{}: Transfer Syntax UID (0002,0010) is {} ({}), a compressed syntax, but Pixel "
                                  "Data (7FE0,0010) holds {} plain bytes, not compressed fragments; the header "
                                  "disagrees with the pixel data, which would be decoded as what they are not. If "
                                  "the pixels are really uncompressed, set the transfer syntax to Explicit VR Little "
                                  "Endian (dcmodify -m \"(0002,0010)=1.2.840.10008.1.2.1\"); otherwise re-export "
                                  "the slice (gdcmconv --raw or dcmdjpeg give an uncompressed copy of a sound file)",
                                  file.string(), s.transfer_syntax, name ? name : "unknown", layout.pixel_length));
    }
    if (!fragments && layout.pixel_length < pixel_bytes)
      throw InvalidInputError(
          fmt::format("{}: truncated pixel data: Pixel Data (7FE0,0010) holds {} bytes but Rows {} × "
                      "Columns {} × {} bytes = {} bytes",
                      file.string(), layout.pixel_length, s.rows, s.cols, s.bits_allocated / 8, pixel_bytes));
  }
  return s;
}

ScalarType scalar_type_of(const Slice& s) {
  bool sign = s.pixel_representation == 1;
  switch (s.bits_allocated) {
    case 8:
      return sign ? ScalarType::int8 : ScalarType::uint8;
    case 16:
      return sign ? ScalarType::int16 : ScalarType::uint16;
    default:
      return sign ? ScalarType::int32 : ScalarType::uint32;
  }
}

std::string series_line(const std::string& uid, const std::vector<Slice>& slices) {
  const Slice& s = slices.front();
  return fmt::format("{} — {} slice(s), description \"{}\", modality {}", uid.empty() ? "(no SeriesInstanceUID)" : uid,
                     slices.size(), s.description, s.modality.empty() ? "?" : s.modality);
}

// Picks the series: the only one, or options.series_uid.
std::vector<Slice> choose_series(const fs::path& folder, std::vector<Slice> all, const std::string& wanted) {
  std::map<std::string, std::vector<Slice>> by_uid;
  for (auto& s : all) by_uid[s.series_uid].push_back(std::move(s));
  std::string listing;
  for (const auto& [uid, slices] : by_uid) listing += "\n  " + series_line(uid, slices);
  if (wanted.empty()) {
    if (by_uid.size() == 1) return std::move(by_uid.begin()->second);
    throw ConfigError(fmt::format("{} holds {} DICOM series; set load.series_uid to the one to read:{}",
                                  folder.string(), by_uid.size(), listing));
  }
  auto it = by_uid.find(wanted);
  if (it == by_uid.end())
    throw ConfigError(fmt::format("{}: load.series_uid '{}' is not among the {} series in the folder:{}",
                                  folder.string(), wanted, by_uid.size(), listing));
  return std::move(it->second);
}

// Every slice must match the first in size, pixel type and orientation.
void check_consistent(const std::vector<Slice>& slices) {
  const Slice& ref = slices.front();
  for (const Slice& s : slices) {
    if (s.rows != ref.rows || s.cols != ref.cols)
      throw InvalidInputError(
          fmt::format("{}: Rows × Columns is {} × {} but {} has {} × {}; all slices of a series "
                      "must have the same size",
                      s.file.string(), s.rows, s.cols, ref.file.string(), ref.rows, ref.cols));
    if (s.bits_allocated != ref.bits_allocated || s.pixel_representation != ref.pixel_representation ||
        s.bits_stored != ref.bits_stored)
      throw InvalidInputError(fmt::format(
          "{}: BitsAllocated/BitsStored/PixelRepresentation are {}/{}/{} but {} has {}/{}/{}; all slices of a series "
          "must store the same pixel type",
          s.file.string(), s.bits_allocated, s.bits_stored, s.pixel_representation, ref.file.string(),
          ref.bits_allocated, ref.bits_stored, ref.pixel_representation));
    if (glm::length(s.row_dir - ref.row_dir) > 1e-3 || glm::length(s.col_dir - ref.col_dir) > 1e-3)
      throw InvalidInputError(
          fmt::format("{}: {} is row {} column {} but {} has row {} column {}; all slices of a "
                      "series must have the same orientation",
                      s.file.string(), field_name(tag_iop), fmt_vec(s.row_dir), fmt_vec(s.col_dir), ref.file.string(),
                      fmt_vec(ref.row_dir), fmt_vec(ref.col_dir)));
    if (std::abs(s.row_spacing - ref.row_spacing) > 1e-4 * ref.row_spacing ||
        std::abs(s.col_spacing - ref.col_spacing) > 1e-4 * ref.col_spacing)
      throw InvalidInputError(
          fmt::format("{}: {} is {}\\{} mm but {} has {}\\{} mm; all slices of a series must have "
                      "the same pixel spacing",
                      s.file.string(), field_name(tag_pixel_spacing), s.row_spacing, s.col_spacing, ref.file.string(),
                      ref.row_spacing, ref.col_spacing));
  }
}

// Sorted positions must be distinct, evenly spaced and without gaps. Returns the median spacing (mm).
double check_slice_spacing(const fs::path& folder, const std::vector<Slice>& slices) {
  std::vector<double> gaps;
  for (std::size_t k = 1; k < slices.size(); ++k) {
    double d = slices[k].position - slices[k - 1].position;
    if (d < duplicate_tolerance_mm)
      throw InvalidInputError(fmt::format(
          "{}: {} and {} are at the same position {} mm (ImagePositionPatient within {} mm along the slice normal); "
          "remove the duplicated slice or separate the two acquisitions",
          folder.string(), slices[k - 1].file.filename().string(), slices[k].file.filename().string(),
          fmt_vec(slices[k].ipp), duplicate_tolerance_mm));
    gaps.push_back(d);
  }
  std::vector<double> sorted = gaps;
  std::sort(sorted.begin(), sorted.end());
  std::size_t n = sorted.size();
  double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  double tolerance = std::max(spacing_relative_tolerance * median, spacing_absolute_floor_mm);
  for (std::size_t k = 0; k < gaps.size(); ++k) {
    const Slice& a = slices[k];
    const Slice& b = slices[k + 1];
    if (gaps[k] >= missing_slice_ratio * median) {
      long missing = std::lround(gaps[k] / median) - 1;
      throw InvalidInputError(fmt::format(
          "{}: missing slice(s): {} (at {:.4f} mm along the normal) and {} (at {:.4f} mm) are {:.4f} mm apart, {:.2f}× "
          "the median slice spacing {:.4f} mm — about {} slice(s) are missing between them",
          folder.string(), a.file.filename().string(), a.position, b.file.filename().string(), b.position, gaps[k],
          gaps[k] / median, median, std::max(1L, missing)));
    }
  }
  for (std::size_t k = 0; k < gaps.size(); ++k) {
    if (std::abs(gaps[k] - median) > tolerance)
      throw InvalidInputError(
          fmt::format("{}: non-uniform slice spacing: {} and {} are {:.4f} mm apart; slice spacing min/median/max is "
                      "{:.4f}/{:.4f}/{:.4f} mm and may differ from the median by at most {:.4f} mm",
                      folder.string(), slices[k].file.filename().string(), slices[k + 1].file.filename().string(),
                      gaps[k], sorted.front(), median, sorted.back(), tolerance));
  }
  return median;
}

Series scan_series(const fs::path& folder, const ReadOptions& options) {
  silence_gdcm();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw IOError(fmt::format("{}: not a folder (a DICOM series is read from the folder that holds its slices)",
                              folder.string()));
  std::vector<fs::path> files;
  fs::directory_iterator it(folder, ec);
  if (ec) throw IOError(fmt::format("{}: cannot list the folder: {}", folder.string(), ec.message()));
  for (const auto& entry : it) {
    if (!entry.is_regular_file(ec)) continue;
    if (entry.path().filename().string().starts_with(".")) continue;  // .DS_Store and friends
    files.push_back(entry.path());
  }
  // Name order only makes messages and ties deterministic; slices are sorted by position below.
  std::sort(files.begin(), files.end());

  std::vector<Slice> all;
  std::size_t dicom_files = 0;
  for (const auto& file : files) {
    std::uint64_t size = fs::file_size(file, ec);
    if (ec) throw IOError(fmt::format("{}: cannot read the file size: {}", file.string(), ec.message()));
    if (!is_dicom_file(file, size)) continue;
    ++dicom_files;
    if (auto slice = read_slice_header(file, size)) all.push_back(std::move(*slice));
  }
  if (all.empty())
    throw InvalidInputError(fmt::format("{}: no DICOM image file found among {} file(s){}", folder.string(),
                                        files.size(),
                                        dicom_files ? fmt::format(" ({} DICOM file(s) without image data)", dicom_files)
                                                    : std::string(" (a DICOM file has 'DICM' at byte 128)")));

  Series series;
  series.slices = choose_series(folder, std::move(all), options.series_uid);
  auto& slices = series.slices;
  check_consistent(slices);
  const Slice& ref = slices.front();
  const glm::dvec3 normal = glm::normalize(glm::cross(ref.row_dir, ref.col_dir));
  for (auto& s : slices) s.position = glm::dot(s.ipp, normal);
  std::stable_sort(slices.begin(), slices.end(),
                   [](const Slice& a, const Slice& b) { return a.position < b.position; });

  double slice_spacing = 0;
  if (slices.size() > 1) {
    slice_spacing = check_slice_spacing(folder, slices);
    // Positions must lie on the normal through the first slice; an in-plane shift means a tilted gantry
    // (sheared stack), which an orthonormal direction matrix cannot represent.
    const double shear_tolerance = 0.05 * std::min(ref.row_spacing, ref.col_spacing);
    for (const auto& s : slices) {
      glm::dvec3 offset = s.ipp - slices.front().ipp;
      glm::dvec3 in_plane = offset - glm::dot(offset, normal) * normal;
      if (glm::length(in_plane) > shear_tolerance)
        throw InvalidInputError(fmt::format(
            "{}: {} is at {} mm, shifted {:.4f} mm within the slice plane from {} (limit {:.4f} mm); sheared stacks "
            "(gantry tilt) are not supported — resample the series first",
            folder.string(), s.file.filename().string(), fmt_vec(s.ipp), glm::length(in_plane),
            slices.front().file.filename().string(), shear_tolerance));
    }
  } else {
    slice_spacing = ref.slice_thickness > 0 ? ref.slice_thickness : 1.0;
    series.warnings.push_back(fmt::format("{}: the series has a single slice; slice spacing set to {} mm ({})",
                                          folder.string(), slice_spacing,
                                          ref.slice_thickness > 0 ? "SliceThickness" : "no SliceThickness given"));
  }

  const Slice& first = slices.front();
  series.type = scalar_type_of(first);
  VolumeHeader& h = series.header;
  h.path = folder;
  h.format = VolumeFormat::dicom;
  h.geometry.dims = {first.cols, first.rows, static_cast<std::int64_t>(slices.size())};
  h.geometry.spacing = {first.col_spacing, first.row_spacing, slice_spacing};
  if (options.spacing) {
    h.geometry.spacing = *options.spacing;
    series.warnings.push_back(
        fmt::format("{}: spacing ({}, {}, {}) mm from load.spacing replaces the DICOM spacing "
                    "({:.4f}, {:.4f}, {:.4f}) mm",
                    folder.string(), options.spacing->x, options.spacing->y, options.spacing->z, first.col_spacing,
                    first.row_spacing, slice_spacing));
  }
  h.geometry.origin = first.ipp;
  h.geometry.direction = glm::dmat3(first.row_dir, first.col_dir, normal);
  check_geometry(folder, h.geometry);
  h.scalar_type = to_string(series.type);
  h.bytes_per_voxel = bytes_per_voxel(series.type);
  checked_voxel_bytes(folder, "Columns × Rows × slices", h.geometry.dims, h.bytes_per_voxel);
  bool per_slice_rescale = false;
  for (const auto& s : slices) {
    h.compressed = h.compressed || s.compressed;
    h.file_bytes += s.file_bytes;
    h.files.push_back(s.file);
    per_slice_rescale = per_slice_rescale || s.slope != first.slope || s.intercept != first.intercept;
  }
  h.rescale_slope = first.slope;
  h.rescale_intercept = first.intercept;
  h.description = fmt::format("DICOM series {}, {} × {} × {} {}, {}{}", series_line(first.series_uid, slices),
                              first.cols, first.rows, slices.size(), h.scalar_type, first.transfer_syntax,
                              per_slice_rescale ? ", rescale slope/intercept vary per slice" : "");
  if (options.keep_stored_values)
    throw ConfigError(
        fmt::format("{}: a DICOM series is read in its own RescaleSlope/RescaleIntercept, which may "
                    "change per slice; its stored values cannot be kept",
                    folder.string()));
  if (options.rescale_slope || options.rescale_intercept)
    series.warnings.push_back(
        fmt::format("{}: load.rescale_slope / load.rescale_intercept are ignored for DICOM, "
                    "which stores RescaleSlope/RescaleIntercept per slice",
                    folder.string()));
  return series;
}

// Keeps only BitsStored bits (unsigned) or sign-extends from bit BitsStored-1 (signed): the unused high
// bits of a 16-bit container may hold overlay bits or garbage.
template <class T>
void apply_bits_stored(T* values, std::size_t count, int bits_stored, bool is_signed) {
  constexpr int bits = sizeof(T) * 8;
  if (bits_stored >= bits) return;
  using U = std::make_unsigned_t<T>;
  const U mask = static_cast<U>((U(1) << bits_stored) - 1);
  for (std::size_t n = 0; n < count; ++n) {
    U u = static_cast<U>(values[n]) & mask;
    if (is_signed && (u >> (bits_stored - 1)) & 1U) u = static_cast<U>(u | static_cast<U>(~mask));
    values[n] = static_cast<T>(u);
  }
}

void fix_bits_stored(std::vector<char>& buffer, ScalarType type, int bits_stored) {
  switch (type) {
    case ScalarType::uint8:
    case ScalarType::int8:
      apply_bits_stored(reinterpret_cast<std::uint8_t*>(buffer.data()), buffer.size(), bits_stored,
                        type == ScalarType::int8);
      break;
    case ScalarType::uint16:
    case ScalarType::int16:
      apply_bits_stored(reinterpret_cast<std::uint16_t*>(buffer.data()), buffer.size() / 2, bits_stored,
                        type == ScalarType::int16);
      break;
    default:
      apply_bits_stored(reinterpret_cast<std::uint32_t*>(buffer.data()), buffer.size() / 4, bits_stored,
                        type == ScalarType::int32);
      break;
  }
}

}  // namespace

VolumeHeader read_dicom_series_header(const fs::path& folder, const ReadOptions& options) {
  return scan_series(folder, options).header;
}

ReadResult read_dicom_series(const fs::path& folder, const ReadOptions& options, const ProgressCallback& progress) {
  Series series = scan_series(folder, options);
  const VolumeHeader& h = series.header;
  const auto& dims = h.geometry.dims;
  const std::size_t slice_voxels = static_cast<std::size_t>(dims[0] * dims[1]);
  const std::size_t slice_bytes = slice_voxels * static_cast<std::size_t>(h.bytes_per_voxel);
  // Peak: the int16 volume, one decoded slice and GDCM's copy of the file's pixel data.
  std::uint64_t peak = checked_voxel_bytes(folder, "Columns × Rows × slices", dims, 2) + 2 * slice_bytes;
  check_memory_for(folder, peak, options.memory_limit_bytes);

  ReadResult result;
  result.header = h;
  result.warnings = series.warnings;
  result.volume.geometry = h.geometry;
  result.volume.voxels.resize(static_cast<std::size_t>(h.geometry.voxel_count()));
  std::vector<char> buffer(slice_bytes);
  const std::size_t n = series.slices.size();
  for (std::size_t k = 0; k < n; ++k) {
    report_progress(progress, "read DICOM", static_cast<double>(k) / static_cast<double>(n));
    const Slice& s = series.slices[k];
    gdcm::ImageReader reader;
    reader.SetFileName(s.file.string().c_str());
    if (!reader.Read())
      throw InvalidInputError(
          fmt::format("{}: GDCM cannot read the image (transfer syntax {})", s.file.string(), s.transfer_syntax));
    const gdcm::Image& image = reader.GetImage();
    if (image.GetDimension(0) != static_cast<unsigned>(s.cols) ||
        image.GetDimension(1) != static_cast<unsigned>(s.rows))
      throw InvalidInputError(fmt::format("{}: the decoded image is {} × {} but Columns × Rows say {} × {}",
                                          s.file.string(), image.GetDimension(0), image.GetDimension(1), s.cols,
                                          s.rows));
    unsigned long length = image.GetBufferLength();
    if (length != slice_bytes)
      throw InvalidInputError(
          fmt::format("{}: the decoded pixel data is {} bytes; Columns {} × Rows {} × {} bytes = {}", s.file.string(),
                      length, s.cols, s.rows, h.bytes_per_voxel, slice_bytes));
    if (!image.GetBuffer(buffer.data()))
      throw InvalidInputError(
          fmt::format("{}: the pixel data cannot be decoded (transfer syntax {}; truncated or "
                      "corrupt)",
                      s.file.string(), s.transfer_syntax));
    fix_bits_stored(buffer, series.type, static_cast<int>(s.bits_stored));
    // GDCM returns pixels in host byte order whatever the transfer syntax.
    convert_to_hu(buffer.data(), series.type, false, slice_voxels, s.slope, s.intercept,
                  result.volume.voxels.data() + k * slice_voxels, s.file, k * slice_voxels);
  }
  report_progress(progress, "read DICOM", 1.0);
  return result;
}

}  // namespace ivorybill::io
