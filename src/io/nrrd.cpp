#include "io/nrrd.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "core/memory.h"
#include "io/gzip.h"
#include "io/mapped_file.h"
#include "io/reader_support.h"

namespace ivorybill::io {
namespace {

// Bytes of header we read before deciding there is no end: a real header is a few kB.
constexpr std::uint64_t max_header_bytes = 1u << 20;

std::uint64_t stream_position(std::istream& in) {
  auto pos = in.rdbuf()->pubseekoff(0, std::ios::cur, std::ios::in);
  return pos < 0 ? 0 : static_cast<std::uint64_t>(pos);
}

// teem's spellings of each scalar type (nrrd/format.html, "type").
bool parse_nrrd_type(const std::string& written, ScalarType& type) {
  static const std::map<std::string, ScalarType> names = {{"signed char", ScalarType::int8},
                                                          {"int8", ScalarType::int8},
                                                          {"int8_t", ScalarType::int8},
                                                          {"uchar", ScalarType::uint8},
                                                          {"unsigned char", ScalarType::uint8},
                                                          {"uint8", ScalarType::uint8},
                                                          {"uint8_t", ScalarType::uint8},
                                                          {"short", ScalarType::int16},
                                                          {"short int", ScalarType::int16},
                                                          {"signed short", ScalarType::int16},
                                                          {"signed short int", ScalarType::int16},
                                                          {"int16", ScalarType::int16},
                                                          {"int16_t", ScalarType::int16},
                                                          {"ushort", ScalarType::uint16},
                                                          {"unsigned short", ScalarType::uint16},
                                                          {"unsigned short int", ScalarType::uint16},
                                                          {"uint16", ScalarType::uint16},
                                                          {"uint16_t", ScalarType::uint16},
                                                          {"int", ScalarType::int32},
                                                          {"signed int", ScalarType::int32},
                                                          {"int32", ScalarType::int32},
                                                          {"int32_t", ScalarType::int32},
                                                          {"uint", ScalarType::uint32},
                                                          {"unsigned int", ScalarType::uint32},
                                                          {"uint32", ScalarType::uint32},
                                                          {"uint32_t", ScalarType::uint32},
                                                          {"float", ScalarType::float32},
                                                          {"double", ScalarType::float64}};
  auto it = names.find(to_lower(trim(written)));
  if (it == names.end()) return false;
  type = it->second;
  return true;
}

// Maps a vector given in the file's space to LPS: each named space differs from LPS by axis flips.
glm::dvec3 space_to_lps_signs(const std::string& space, bool& known) {
  const std::string s = to_lower(space);
  known = true;
  if (s == "left-posterior-superior" || s == "lps") return {1, 1, 1};
  if (s == "right-anterior-superior" || s == "ras") return {-1, -1, 1};
  if (s == "left-anterior-superior" || s == "las") return {1, -1, 1};
  known = false;
  return {1, 1, 1};
}

// "(1.5,0,0) (0,1.5,0) (0,0,2)" -> three vectors. "none" marks a non-spatial axis, which a 3-D scalar
// volume cannot have.
std::vector<glm::dvec3> parse_vectors(const std::string& text, std::size_t count, const std::filesystem::path& file,
                                      const std::string& field) {
  std::vector<glm::dvec3> out;
  std::size_t pos = 0;
  while (true) {
    std::size_t b = text.find_first_not_of(" \t", pos);
    if (b == std::string::npos) break;
    if (text.compare(b, 4, "none") == 0)
      throw InvalidInputError(
          fmt::format("{}: {} is \"{}\": axis {} is \"none\" (not spatial); a CT volume needs "
                      "three spatial axes",
                      file.string(), field, trim(text), out.size()));
    if (text[b] != '(')
      throw InvalidInputError(
          fmt::format("{}: {} is \"{}\": expected vectors written as (x,y,z)", file.string(), field, trim(text)));
    std::size_t e = text.find(')', b);
    if (e == std::string::npos)
      throw InvalidInputError(
          fmt::format("{}: {} is \"{}\": a vector has no closing ')'", file.string(), field, trim(text)));
    std::string inner = text.substr(b + 1, e - b - 1);
    std::replace(inner.begin(), inner.end(), ',', ' ');
    auto v = parse_doubles(inner, 3, file, field);
    out.emplace_back(v[0], v[1], v[2]);
    pos = e + 1;
  }
  if (out.size() != count)
    throw InvalidInputError(
        fmt::format("{}: {} is \"{}\": {} vectors, expected {}", file.string(), field, trim(text), out.size(), count));
  return out;
}

// "space units": quoted unit names, one per axis. Returns the factor to mm.
double space_unit_to_mm(const std::string& text, const std::filesystem::path& file) {
  std::vector<std::string> units;
  std::size_t pos = 0;
  while ((pos = text.find('"', pos)) != std::string::npos) {
    std::size_t e = text.find('"', pos + 1);
    if (e == std::string::npos) break;
    units.push_back(to_lower(text.substr(pos + 1, e - pos - 1)));
    pos = e + 1;
  }
  if (units.size() != 3)
    throw InvalidInputError(
        fmt::format("{}: space units is \"{}\"; expected three quoted units such as \"mm\" \"mm\" \"mm\"",
                    file.string(), trim(text)));
  if (!std::all_of(units.begin(), units.end(), [&](const std::string& u) { return u == units[0]; }))
    throw InvalidInputError(
        fmt::format("{}: space units is \"{}\"; the axes must share one unit", file.string(), trim(text)));
  const std::string& u = units[0];
  if (u == "mm" || u == "millimeter" || u == "millimeters" || u.empty()) return 1.0;
  if (u == "m" || u == "meter" || u == "meters") return 1000.0;
  if (u == "cm") return 10.0;
  if (u == "um" || u == "µm" || u == "micron" || u == "microns") return 1e-3;
  throw InvalidInputError(
      fmt::format("{}: space units is \"{}\"; supported units are mm, cm, m and um", file.string(), u));
}

// Fields ivorybill reads are handled below; these are valid NRRD fields that carry nothing a CT volume
// needs, so they are accepted silently (field names with spaces removed, as teem compares them).
const std::set<std::string> ignored_fields = {
    "kinds", "labels", "units",  "centers",     "centerings",       "thicknesses", "axismins",  "axismaxs",      "min",
    "max",   "oldmin", "oldmax", "sampleunits", "measurementframe", "number",      "blocksize", "spacedimension"};

}  // namespace

std::string nrrd_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string nrrd_unescape(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\\' && i + 1 < text.size() && (text[i + 1] == '\\' || text[i + 1] == 'n')) {
      out += text[i + 1] == 'n' ? '\n' : '\\';
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

namespace {

// The "field: value" lines of a header, by normalised name (lower case, spaces removed, as teem compares
// them). Each field is taken once, so what is left at the end is what ivorybill did not read.
struct HeaderFields {
  std::map<std::string, std::string> values;   // normalised name -> value
  std::map<std::string, std::string> written;  // normalised name -> name as written, for messages
  bool blank_seen = false;                     // a blank line ends the header; attached data follow it

  std::optional<std::string> take(const std::string& norm) {
    auto it = values.find(norm);
    if (it == values.end()) return std::nullopt;
    std::string v = trim(it->second);
    values.erase(it);
    return v;
  }

  std::string require(const std::string& norm, const std::string& name, const std::filesystem::path& file) {
    auto v = take(norm);
    if (!v)
      throw InvalidInputError(
          fmt::format("{}: the NRRD header has no \"{}\" field, which is required", file.string(), name));
    return *v;
  }
};

// The x of the "NRRD000x" line.
int read_magic(std::istream& in, const std::filesystem::path& file) {
  std::string line;
  read_header_line(in, line, file, 64);
  if (line.size() != 8 || line.compare(0, 7, "NRRD000") != 0 || line[7] < '1' || line[7] > '9')
    throw InvalidInputError(
        fmt::format("{}: wrong magic: the file starts with \"{}\" but a NRRD file starts with "
                    "\"NRRD0001\" ... \"NRRD0005\"",
                    file.string(), line.substr(0, 16)));
  return line[7] - '0';
}

// The lines after the magic up to the blank line (or the end of the file): fields into the result,
// key:=value lines into h.key_values, comments skipped.
HeaderFields read_fields(std::istream& in, const std::filesystem::path& file, NrrdHeader& h) {
  HeaderFields fields;
  std::string line;
  while (read_header_line(in, line, file)) {
    if (stream_position(in) > max_header_bytes)
      throw InvalidInputError(fmt::format("{}: no blank line ends the NRRD header within the first {} bytes",
                                          file.string(), max_header_bytes));
    if (line.empty()) {
      fields.blank_seen = true;
      break;
    }
    if (line[0] == '#') continue;
    std::size_t kv = line.find(":=");
    std::size_t colon = line.find(": ");
    if (kv != std::string::npos && (colon == std::string::npos || kv < colon)) {
      h.key_values.emplace_back(nrrd_unescape(line.substr(0, kv)), nrrd_unescape(line.substr(kv + 2)));
      continue;
    }
    if (colon == std::string::npos)
      throw InvalidInputError(fmt::format("{}: header line \"{}\" is neither \"field: value\" nor \"key:=value\"",
                                          file.string(), line.substr(0, 80)));
    std::string name = line.substr(0, colon);
    std::string norm = to_lower(name);
    norm.erase(std::remove(norm.begin(), norm.end(), ' '), norm.end());
    if (fields.values.count(norm))
      throw InvalidInputError(fmt::format("{}: field \"{}\" appears twice in the header", file.string(), name));
    fields.values[norm] = line.substr(colon + 2);
    fields.written[norm] = name;
  }
  return fields;
}

void read_type(HeaderFields& fields, const std::filesystem::path& file, NrrdHeader& h) {
  const std::string type = fields.require("type", "type", file);
  if (!parse_nrrd_type(type, h.type))
    throw InvalidInputError(
        fmt::format("{}: type is \"{}\"; supported types are signed/unsigned char, short, int, "
                    "float and double (64-bit integers and block are not)",
                    file.string(), type));
  h.type_name = type;
}

// "dimension" and "sizes"; needs the type to check the voxel bytes.
void read_sizes(HeaderFields& fields, const std::filesystem::path& file, NrrdHeader& h) {
  const std::string dimension = fields.require("dimension", "dimension", file);
  std::int64_t dim = parse_int(dimension, file, "dimension");
  if (dim != 3)
    throw InvalidInputError(fmt::format("{}: dimension is {}; ivorybill reads 3-D scalar volumes only (dimension: 3){}",
                                        file.string(), dim,
                                        dim == 4 ? " — a 4-D file is a time series or a vector/multi-component volume; "
                                                   "extract one 3-D scalar volume first"
                                                 : ""));

  auto sizes = parse_doubles(fields.require("sizes", "sizes", file), 3, file, "sizes");
  for (int a = 0; a < 3; ++a) {
    if (sizes[a] != std::floor(sizes[a]) || sizes[a] < 1 || sizes[a] > 9e18)
      throw InvalidInputError(
          fmt::format("{}: sizes axis {} is {}; sizes must be positive integers", file.string(), a, sizes[a]));
    h.sizes[a] = static_cast<std::int64_t>(sizes[a]);
  }
  h.geometry.dims = h.sizes;
  checked_voxel_bytes(file, "sizes", h.sizes, bytes_per_voxel(h.type));
}

// "encoding" and "endian". Returns the encoding as written (lower case), which later messages quote.
std::string read_encoding(HeaderFields& fields, const std::filesystem::path& file, NrrdHeader& h) {
  const std::string encoding = to_lower(fields.require("encoding", "encoding", file));
  if (encoding == "raw")
    h.encoding = NrrdEncoding::raw;
  else if (encoding == "gzip" || encoding == "gz")
    h.encoding = NrrdEncoding::gzip;
  else
    throw InvalidInputError(
        fmt::format("{}: encoding is \"{}\"; supported encodings are raw, gzip and gz", file.string(), encoding));

  if (auto endian = fields.take("endian")) {
    std::string e = to_lower(*endian);
    if (e == "big")
      h.big_endian = true;
    else if (e != "little")
      throw InvalidInputError(fmt::format("{}: endian is \"{}\"; it must be little or big", file.string(), *endian));
  } else if (bytes_per_voxel(h.type) > 1) {
    throw InvalidInputError(
        fmt::format("{}: the NRRD header has no \"endian\" field, which type \"{}\" ({} bytes per "
                    "voxel) requires",
                    file.string(), h.type_name, bytes_per_voxel(h.type)));
  }
  return encoding;
}

// "byte skip", "line skip" and "data file": where the voxel data are.
void read_data_place(HeaderFields& fields, const std::filesystem::path& file, const std::string& encoding,
                     bool allow_outside, NrrdHeader& h) {
  if (auto v = fields.take("byteskip")) {
    h.byte_skip = parse_int(*v, file, "byte skip");
    if (h.byte_skip < -1)
      throw InvalidInputError(fmt::format("{}: byte skip is {}; it must be -1 or >= 0", file.string(), h.byte_skip));
    if (h.byte_skip == -1 && h.encoding != NrrdEncoding::raw)
      throw InvalidInputError(fmt::format(
          "{}: byte skip is -1, which is only allowed with raw encoding (encoding is {})", file.string(), encoding));
  }
  if (auto v = fields.take("lineskip")) {
    h.line_skip = parse_int(*v, file, "line skip");
    if (h.line_skip < 0)
      throw InvalidInputError(fmt::format("{}: line skip is {}; it must be >= 0", file.string(), h.line_skip));
  }

  if (auto v = fields.take("datafile")) {
    const std::string& df = *v;
    if (df == "LIST" || df.rfind("LIST ", 0) == 0 || df.find('%') != std::string::npos)
      throw InvalidInputError(
          fmt::format("{}: data file is \"{}\"; a volume split over several data files is not "
                      "supported, give one data file",
                      file.string(), df));
    h.data_file = detached_data_file(file, df, "data file", allow_outside);
    h.detached = true;
  } else {
    if (!fields.blank_seen)
      throw InvalidInputError(
          fmt::format("{}: the header has no \"data file\" field and no blank line before attached "
                      "data; the file ends inside the header (truncated?)",
                      file.string()));
    h.data_file = file;
  }
}

// "space": the axis flips from the file's space to LPS, with a warning when the space is absent or unknown.
glm::dvec3 read_space(HeaderFields& fields, const std::filesystem::path& file, NrrdHeader& h) {
  glm::dvec3 signs{1, 1, 1};
  if (auto v = fields.take("space")) {
    h.space = *v;
    bool known = false;
    signs = space_to_lps_signs(*v, known);
    if (to_lower(*v).find("time") != std::string::npos)
      throw InvalidInputError(
          fmt::format("{}: space is \"{}\", a space with time; ivorybill reads 3-D volumes only", file.string(), *v));
    if (!known)
      h.warnings.push_back(fmt::format(
          "{}: space \"{}\" is not an anatomical frame; assumed left-posterior-superior (LPS)", file.string(), *v));
  } else if (fields.values.count("spacedimension")) {
    h.warnings.push_back(
        fmt::format("{}: the header gives \"space dimension\" but no anatomical space; assumed "
                    "left-posterior-superior (LPS)",
                    file.string()));
  } else {
    h.warnings.push_back(
        fmt::format("{}: the header has no \"space\" field; assumed left-posterior-superior (LPS)", file.string()));
  }
  return signs;
}

// Voxel size and axes from "space directions" (preferred) or "spacings", in mm and LPS.
void read_axes(HeaderFields& fields, const std::filesystem::path& file, const glm::dmat3& flip, double unit,
               NrrdHeader& h) {
  auto directions = fields.take("spacedirections");
  auto spacings = fields.take("spacings");
  if (directions) {
    auto vs = parse_vectors(*directions, 3, file, "space directions");
    for (int a = 0; a < 3; ++a) {
      glm::dvec3 v = flip * vs[a] * unit;
      double len = glm::length(v);
      if (!(len > 0) || !std::isfinite(len))
        throw InvalidInputError(
            fmt::format("{}: space directions axis {} is ({},{},{}); it must be a finite non-zero vector",
                        file.string(), a, vs[a].x, vs[a].y, vs[a].z));
      h.geometry.spacing[a] = len;
      h.geometry.direction[a] = v / len;
    }
    if (spacings)
      h.warnings.push_back(fmt::format(
          "{}: both \"space directions\" and \"spacings\" are given; used space directions", file.string()));
  } else if (spacings) {
    auto s = parse_doubles(*spacings, 3, file, "spacings");
    for (int a = 0; a < 3; ++a) h.geometry.spacing[a] = s[a] * unit;
  } else {
    h.warnings.push_back(
        fmt::format("{}: the header gives neither \"space directions\" nor \"spacings\"; assumed 1 mm "
                    "voxels",
                    file.string()));
  }
}

// Physical point = space origin + sum_k index_k * space_direction_k (NRRD), the same model as ImageGeometry
// with spacing = |direction_k|.
void read_geometry(HeaderFields& fields, const std::filesystem::path& file, NrrdHeader& h) {
  double unit = 1.0;
  if (auto v = fields.take("spaceunits")) unit = space_unit_to_mm(*v, file);
  const glm::dvec3 signs = read_space(fields, file, h);
  const glm::dmat3 flip(glm::dvec3(signs.x, 0, 0), glm::dvec3(0, signs.y, 0), glm::dvec3(0, 0, signs.z));
  read_axes(fields, file, flip, unit, h);
  if (auto v = fields.take("spaceorigin")) {
    auto o = parse_vectors(*v, 1, file, "space origin");
    h.geometry.origin = flip * o[0] * unit;
  }
}

void warn_unread_fields(const HeaderFields& fields, const std::filesystem::path& file, NrrdHeader& h) {
  for (const auto& [norm, value] : fields.values) {
    if (!ignored_fields.count(norm))
      h.warnings.push_back(
          fmt::format("{}: unknown NRRD field \"{}\" ignored", file.string(), fields.written.at(norm)));
  }
}

}  // namespace

NrrdHeader parse_nrrd_header(const std::filesystem::path& file, bool allow_data_outside_header_folder) {
  NrrdHeader h;
  h.header_file = file;
  const std::uint64_t size = file_size_of(file);
  if (size == 0)
    throw InvalidInputError(
        fmt::format("{}: file is empty (0 bytes); a NRRD file starts with \"NRRD000x\"", file.string()));
  std::ifstream in = open_binary(file);
  h.version = read_magic(in, file);
  HeaderFields fields = read_fields(in, file, h);
  h.header_bytes = fields.blank_seen ? stream_position(in) : size;

  // In this order: the sizes check needs the type, the endian check the type, byte skip the encoding.
  read_type(fields, file, h);
  read_sizes(fields, file, h);
  const std::string encoding = read_encoding(fields, file, h);
  read_data_place(fields, file, encoding, allow_data_outside_header_folder, h);
  read_geometry(fields, file, h);
  if (auto v = fields.take("content")) h.content = *v;
  warn_unread_fields(fields, file, h);
  check_geometry(file, h.geometry);
  return h;
}

namespace {

struct DataLocation {
  std::uint64_t offset = 0;      // where raw data (or the compressed stream) starts in the data file
  std::uint64_t file_bytes = 0;  // size of the data file
};

// Applies "line skip" (lines are counted in the data file, before decompression) and, for raw data,
// "byte skip". Checks raw data against the file size.
DataLocation locate_data(const NrrdHeader& h, std::uint64_t stored_bytes, std::vector<std::string>& warnings) {
  DataLocation loc;
  loc.file_bytes = file_size_of(h.data_file);
  loc.offset = h.detached ? 0 : h.header_bytes;
  if (h.line_skip > 0) {
    std::ifstream s = open_binary(h.data_file);
    s.seekg(static_cast<std::streamoff>(loc.offset));
    for (std::int64_t n = 0; n < h.line_skip; ++n) {
      s.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
      if (!s || s.eof())
        throw InvalidInputError(fmt::format("{}: line skip is {} but the data file {} has only {} lines",
                                            h.header_file.string(), h.line_skip, h.data_file.string(), n));
    }
    loc.offset = static_cast<std::uint64_t>(s.tellg());
  }
  const std::uint64_t slice = static_cast<std::uint64_t>(h.sizes[0] * h.sizes[1]) * bytes_per_voxel(h.type);
  if (h.encoding == NrrdEncoding::raw) {
    if (h.byte_skip == -1) {
      if (loc.file_bytes < loc.offset + stored_bytes)
        throw InvalidInputError(
            fmt::format("{}: file is truncated: sizes and type declare {} bytes of voxel data but {} holds {} bytes "
                        "after the header",
                        h.header_file.string(), stored_bytes, h.data_file.string(),
                        loc.file_bytes > loc.offset ? loc.file_bytes - loc.offset : 0));
      loc.offset = loc.file_bytes - stored_bytes;
    } else {
      loc.offset += static_cast<std::uint64_t>(h.byte_skip);
      check_raw_data_size(h.data_file, loc.file_bytes, loc.offset, stored_bytes, slice, "sizes × type", warnings);
    }
  } else if (loc.file_bytes <= loc.offset) {
    throw InvalidInputError(fmt::format("{}: file is truncated: no compressed data after byte {} (file size {})",
                                        h.data_file.string(), loc.offset, loc.file_bytes));
  }
  return loc;
}

VolumeHeader to_volume_header(const NrrdHeader& h, const DataLocation& loc, const ReadOptions& options) {
  VolumeHeader v;
  v.path = h.header_file;
  v.format = VolumeFormat::nrrd;
  v.geometry = h.geometry;
  apply_spacing_option(v.geometry, options);
  v.scalar_type = to_string(h.type);
  v.bytes_per_voxel = bytes_per_voxel(h.type);
  v.compressed = h.encoding == NrrdEncoding::gzip;
  v.file_bytes = loc.file_bytes > loc.offset ? loc.file_bytes - loc.offset : 0;
  v.files = {h.data_file};
  apply_rescale_options(v, options);
  v.description = fmt::format("NRRD{:04d} {} {}×{}×{} {}{}", h.version, h.type_name, h.sizes[0], h.sizes[1], h.sizes[2],
                              v.compressed ? "gzip" : "raw", h.content.empty() ? "" : ", " + h.content);
  return v;
}

std::string gzip_field(const NrrdHeader& h) {
  return fmt::format("the header ({}, sizes {} {} {})", h.type_name, h.sizes[0], h.sizes[1], h.sizes[2]);
}

// Streams the voxel data of `h` into `sink`.
void read_nrrd_data(const NrrdHeader& h, const DataLocation& loc, VoxelSink& sink) {
  std::ifstream in = open_binary(h.data_file);
  in.seekg(static_cast<std::streamoff>(loc.offset));
  if (h.encoding == NrrdEncoding::raw) {
    read_raw_into(in, sink.stored_bytes(), sink, h.data_file, loc.offset);
    return;
  }
  // For compressed data, byte skip counts decompressed bytes (teem nrrd format, "byte skip").
  sink.skip(static_cast<std::uint64_t>(h.byte_skip));
  inflate_exactly(
      in, loc.file_bytes - loc.offset, static_cast<std::uint64_t>(h.byte_skip) + sink.stored_bytes(),
      [&sink](const unsigned char* d, std::size_t n) { sink.consume(d, n); }, h.data_file, gzip_field(h));
}

// Whole-buffer inflation straight into the result's memory (`dest`, `stored_bytes` long: the stored voxels
// are as wide as the result's), when it applies: gzip data without a byte skip, and memory for the mapped
// compressed bytes beside the streamed read's peak (`streamed_peak`). False: use read_nrrd_data.
bool inflate_in_place(const NrrdHeader& h, const DataLocation& loc, unsigned char* dest, std::uint64_t stored_bytes,
                      std::uint64_t streamed_peak, std::uint64_t memory_limit) {
  if (h.encoding != NrrdEncoding::gzip || h.byte_skip != 0) return false;
  const std::uint64_t compressed = loc.file_bytes - loc.offset;
  const std::uint64_t limit = memory_limit ? memory_limit : available_memory_bytes();
  if (streamed_peak + compressed > limit) return false;  // zlib's streamed path needs no room for them
  std::optional<MappedFileRange> mapped;
  try {
    mapped.emplace(h.data_file, loc.offset, compressed);
  } catch (const IOError&) {
    return false;  // a file system that cannot map files: the streamed read reads it
  }
  inflate_buffer_exactly(mapped->data(), mapped->size(), dest, stored_bytes, h.data_file, gzip_field(h));
  return true;
}

// Passes stored voxels already in the result's memory through `sink`'s conversion, a piece at a time
// through a copy (the conversion writes where it reads).
void convert_in_place(unsigned char* stored, std::uint64_t stored_bytes, VoxelSink& sink) {
  std::vector<unsigned char> piece(
      static_cast<std::size_t>(std::min<std::uint64_t>(read_chunk_bytes, std::max<std::uint64_t>(stored_bytes, 1))));
  for (std::uint64_t at = 0; at < stored_bytes; at += piece.size()) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(piece.size(), stored_bytes - at));
    std::memcpy(piece.data(), stored + at, n);
    sink.consume(piece.data(), n);
  }
}

}  // namespace

VolumeHeader read_nrrd_header(const std::filesystem::path& file, const ReadOptions& options) {
  NrrdHeader h = parse_nrrd_header(file, options.allow_data_outside_header_folder);
  std::vector<std::string> warnings;
  std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * bytes_per_voxel(h.type);
  DataLocation loc = locate_data(h, stored, warnings);
  return to_volume_header(h, loc, options);
}

ReadResult read_nrrd(const std::filesystem::path& file, const ReadOptions& options, const ProgressCallback& progress) {
  NrrdHeader h = parse_nrrd_header(file, options.allow_data_outside_header_folder);
  ReadResult result;
  result.warnings = h.warnings;
  std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * bytes_per_voxel(h.type);
  DataLocation loc = locate_data(h, stored, result.warnings);
  result.header = to_volume_header(h, loc, options);
  check_geometry(file, result.header.geometry);
  check_read_memory(result.header, options);

  result.volume = allocate_volume(result.header.geometry);
  const bool swap = h.big_endian && bytes_per_voxel(h.type) > 1;
  VoxelSink sink(static_cast<std::uint64_t>(h.geometry.voxel_count()), bytes_per_voxel(h.type),
                 hu_converter(result.volume, h.type, swap, result.header.rescale_slope, result.header.rescale_intercept,
                              h.data_file),
                 progress, h.data_file);
  // 16-bit stored voxels (what CT scanners and 3D Slicer write) fit the int16 result exactly, so gzip data
  // inflate whole into it; stored int16 HU are then the result as they are, others are converted in place.
  auto* dest = reinterpret_cast<unsigned char*>(result.volume.voxels.data());
  report_progress(progress, read_task(h.data_file), 0.0);
  if (bytes_per_voxel(h.type) == sizeof(std::int16_t) &&
      inflate_in_place(h, loc, dest, stored,
                       streamed_read_peak_bytes(static_cast<std::uint64_t>(h.geometry.voxel_count()), 2, true),
                       options.memory_limit_bytes)) {
    const bool as_stored = h.type == ScalarType::int16 && !swap && result.header.rescale_slope == 1.0 &&
                           result.header.rescale_intercept == 0.0;
    if (as_stored)
      report_progress(progress, read_task(h.data_file), 1.0);
    else
      convert_in_place(dest, stored, sink);
    return result;
  }
  read_nrrd_data(h, loc, sink);
  return result;
}

LabelMap read_label_map(const std::filesystem::path& file, const ReadOptions& options,
                        const ProgressCallback& progress) {
  NrrdHeader h = parse_nrrd_header(file, options.allow_data_outside_header_folder);
  if (h.type != ScalarType::uint8)
    throw InvalidInputError(
        fmt::format("{}: type is \"{}\"; a label map must be uchar (unsigned 8-bit)", file.string(), h.type_name));
  std::vector<std::string> warnings;
  std::uint64_t count = static_cast<std::uint64_t>(h.geometry.voxel_count());
  DataLocation loc = locate_data(h, count, warnings);
  // The label map itself plus one chunk and zlib's buffers.
  std::uint64_t peak = streamed_read_peak_bytes(count, 1, h.encoding == NrrdEncoding::gzip) - count;
  check_memory_for(file, peak, options.memory_limit_bytes);
  LabelMap labels;
  labels.geometry = h.geometry;
  apply_spacing_option(labels.geometry, options);
  labels.voxels.resize(static_cast<std::size_t>(count));
  if (inflate_in_place(h, loc, labels.voxels.data(), count, peak + count, options.memory_limit_bytes)) return labels;
  VoxelSink sink(count, 1, label_copier(labels), progress, h.data_file);
  read_nrrd_data(h, loc, sink);
  return labels;
}

}  // namespace ivorybill::io
