#include "io/metaimage.h"

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "io/gzip.h"
#include "io/reader_support.h"

namespace ivorybill::io {
namespace {

constexpr std::uint64_t max_header_bytes = 1u << 20;

bool parse_element_type(const std::string& name, ScalarType& type) {
  static const std::map<std::string, ScalarType> names = {
      {"MET_CHAR", ScalarType::int8},     {"MET_UCHAR", ScalarType::uint8},   {"MET_SHORT", ScalarType::int16},
      {"MET_USHORT", ScalarType::uint16}, {"MET_INT", ScalarType::int32},     {"MET_UINT", ScalarType::uint32},
      {"MET_FLOAT", ScalarType::float32}, {"MET_DOUBLE", ScalarType::float64}};
  auto it = names.find(name);
  if (it == names.end()) return false;
  type = it->second;
  return true;
}

bool parse_bool(const std::string& value, const std::filesystem::path& file, const std::string& key) {
  std::string v = to_lower(value);
  if (v == "true" || v == "1") return true;
  if (v == "false" || v == "0") return false;
  throw InvalidInputError(fmt::format("{}: {} is \"{}\"; it must be True or False", file.string(), key, value));
}

// ITK orientation code letters name the side each axis comes *from* ("RAI": i runs from right to left,
// so +i is +L in LPS). Returns the unit LPS vector of one letter.
bool orientation_letter(char c, glm::dvec3& v) {
  switch (std::toupper(static_cast<unsigned char>(c))) {
    case 'R':
      v = {1, 0, 0};
      return true;
    case 'L':
      v = {-1, 0, 0};
      return true;
    case 'A':
      v = {0, 1, 0};
      return true;
    case 'P':
      v = {0, -1, 0};
      return true;
    case 'I':
      v = {0, 0, 1};
      return true;
    case 'S':
      v = {0, 0, -1};
      return true;
  }
  return false;
}

// Keys that carry nothing ivorybill needs; accepted silently.
const std::set<std::string> ignored_keys = {"comment",    "objectsubtype", "transformtype",  "name",
                                            "id",         "parentid",      "color",          "centerofrotation",
                                            "elementmin", "elementmax",    "elementsize",    "modality",
                                            "sequenceid", "distanceunits", "acquisitiondate"};

}  // namespace

MetaImageHeader parse_metaimage_header(const std::filesystem::path& file, bool allow_data_outside_header_folder) {
  MetaImageHeader h;
  h.header_file = file;
  const std::uint64_t size = file_size_of(file);
  if (size == 0)
    throw InvalidInputError(
        fmt::format("{}: file is empty (0 bytes); a MetaImage header starts with ObjectType = Image", file.string()));
  std::ifstream in = open_binary(file);

  std::map<std::string, std::string> values;   // lower-case key -> value
  std::map<std::string, std::string> written;  // lower-case key -> key as written
  std::string line;
  bool first = true, ended = false;
  while (read_header_line(in, line, file)) {
    auto pos = in.rdbuf()->pubseekoff(0, std::ios::cur, std::ios::in);
    if (pos > static_cast<std::streamoff>(max_header_bytes))
      throw InvalidInputError(
          fmt::format("{}: no ElementDataFile line ends the MetaImage header within the first {} bytes", file.string(),
                      max_header_bytes));
    if (trim(line).empty()) continue;
    std::size_t eq = line.find('=');
    if (eq == std::string::npos) {
      if (first)
        throw InvalidInputError(
            fmt::format("{}: wrong magic: the file starts with \"{}\" but a MetaImage header starts "
                        "with \"ObjectType = Image\" (or NDims = 3)",
                        file.string(), line.substr(0, 40)));
      throw InvalidInputError(
          fmt::format("{}: header line \"{}\" is not \"Key = Value\"", file.string(), line.substr(0, 80)));
    }
    std::string key = trim(line.substr(0, eq));
    std::string value = trim(line.substr(eq + 1));
    std::string norm = to_lower(key);
    if (first && norm != "objecttype" && norm != "ndims")
      throw InvalidInputError(
          fmt::format("{}: wrong magic: the first key is \"{}\" but a MetaImage header starts with "
                      "\"ObjectType = Image\" (or NDims = 3)",
                      file.string(), key.substr(0, 40)));
    first = false;
    if (values.count(norm))
      throw InvalidInputError(fmt::format("{}: key {} appears twice in the header", file.string(), key));
    values[norm] = value;
    written[norm] = key;
    // MetaIO: ElementDataFile is the last key; with LOCAL the data start on the next byte.
    if (norm == "elementdatafile") {
      ended = true;
      h.data_offset = static_cast<std::uint64_t>(in.rdbuf()->pubseekoff(0, std::ios::cur, std::ios::in));
      break;
    }
  }
  if (!ended)
    throw InvalidInputError(
        fmt::format("{}: the MetaImage header has no ElementDataFile line, which must end it "
                    "(truncated file?)",
                    file.string()));

  auto take = [&](const std::string& norm) -> std::optional<std::string> {
    auto it = values.find(norm);
    if (it == values.end()) return std::nullopt;
    std::string v = it->second;
    values.erase(it);
    return v;
  };
  auto require = [&](const std::string& norm, const std::string& key) {
    auto v = take(norm);
    if (!v)
      throw InvalidInputError(
          fmt::format("{}: the MetaImage header has no {} key, which is required", file.string(), key));
    return *v;
  };

  if (auto v = take("objecttype"); v && to_lower(*v) != "image")
    throw InvalidInputError(fmt::format("{}: ObjectType is \"{}\"; only Image is a volume", file.string(), *v));
  std::int64_t ndims = parse_int(require("ndims", "NDims"), file, "NDims");
  if (ndims != 3)
    throw InvalidInputError(
        fmt::format("{}: NDims is {}; ivorybill reads 3-D volumes only (NDims = 3)", file.string(), ndims));
  auto dims = parse_doubles(require("dimsize", "DimSize"), 3, file, "DimSize");
  for (int a = 0; a < 3; ++a) {
    if (dims[a] != std::floor(dims[a]) || dims[a] < 1 || dims[a] > 9e18)
      throw InvalidInputError(
          fmt::format("{}: DimSize axis {} is {}; sizes must be positive integers", file.string(), a, dims[a]));
    h.geometry.dims[a] = static_cast<std::int64_t>(dims[a]);
  }
  h.element_type = require("elementtype", "ElementType");
  if (!parse_element_type(h.element_type, h.type))
    throw InvalidInputError(
        fmt::format("{}: ElementType is \"{}\"; supported types are MET_CHAR, MET_UCHAR, MET_SHORT, "
                    "MET_USHORT, MET_INT, MET_UINT, MET_FLOAT and MET_DOUBLE",
                    file.string(), h.element_type));
  checked_voxel_bytes(file, "DimSize", h.geometry.dims, bytes_per_voxel(h.type));
  if (auto v = take("elementnumberofchannels"); v && parse_int(*v, file, "ElementNumberOfChannels") != 1)
    throw InvalidInputError(
        fmt::format("{}: ElementNumberOfChannels is {}; a CT volume has one channel", file.string(), *v));
  if (auto v = take("binarydata"); v && !parse_bool(*v, file, "BinaryData"))
    throw InvalidInputError(
        fmt::format("{}: BinaryData is False (ASCII voxels), which ivorybill does not read", file.string()));

  // Byte order: BinaryDataByteOrderMSB and ElementByteOrderMSB are synonyms in MetaIO.
  auto msb1 = take("binarydatabyteordermsb");
  auto msb2 = take("elementbyteordermsb");
  if (msb1) h.big_endian = parse_bool(*msb1, file, "BinaryDataByteOrderMSB");
  if (msb2) {
    bool b = parse_bool(*msb2, file, "ElementByteOrderMSB");
    if (msb1 && b != h.big_endian)
      throw InvalidInputError(
          fmt::format("{}: BinaryDataByteOrderMSB is {} but ElementByteOrderMSB is {}", file.string(), *msb1, *msb2));
    h.big_endian = b;
  }
  if (auto v = take("compresseddata")) h.compressed = parse_bool(*v, file, "CompressedData");
  if (auto v = take("compresseddatasize")) {
    h.compressed_size = parse_int(*v, file, "CompressedDataSize");
    if (h.compressed_size < 1)
      throw InvalidInputError(
          fmt::format("{}: CompressedDataSize is {}; it must be > 0", file.string(), h.compressed_size));
  }
  if (auto v = take("headersize")) {
    h.header_size = parse_int(*v, file, "HeaderSize");
    if (h.header_size < -1)
      throw InvalidInputError(fmt::format("{}: HeaderSize is {}; it must be -1 or >= 0", file.string(), h.header_size));
    if (h.header_size == -1 && h.compressed)
      throw InvalidInputError(fmt::format("{}: HeaderSize -1 cannot be used with CompressedData True", file.string()));
  }

  // ElementSpacing is the distance between voxel centres; ElementSize (voxel extent) is only a fallback.
  if (auto v = take("elementspacing")) {
    auto s = parse_doubles(*v, 3, file, "ElementSpacing");
    h.geometry.spacing = {s[0], s[1], s[2]};
    take("elementsize");
  } else if (auto sz = take("elementsize")) {
    auto s = parse_doubles(*sz, 3, file, "ElementSize");
    h.geometry.spacing = {s[0], s[1], s[2]};
  } else {
    h.warnings.push_back(fmt::format("{}: no ElementSpacing; assumed 1 mm voxels", file.string()));
  }
  // Offset, Origin and Position are synonyms in MetaIO.
  int origin_keys = 0;
  for (const char* key : {"offset", "origin", "position"}) {
    if (auto v = take(key)) {
      auto o = parse_doubles(*v, 3, file, written[key]);
      glm::dvec3 origin(o[0], o[1], o[2]);
      if (origin_keys++ && origin != h.geometry.origin)
        throw InvalidInputError(fmt::format("{}: Offset, Origin and Position disagree", file.string()));
      h.geometry.origin = origin;
    }
  }
  int matrix_keys = 0;
  for (const char* key : {"transformmatrix", "rotation", "orientation"}) {
    if (auto v = take(key)) {
      auto m = parse_doubles(*v, 9, file, written[key]);
      glm::dmat3 d;
      for (int axis = 0; axis < 3; ++axis) d[axis] = glm::dvec3(m[3 * axis], m[3 * axis + 1], m[3 * axis + 2]);
      if (matrix_keys++ && d != h.geometry.direction)
        throw InvalidInputError(fmt::format("{}: TransformMatrix, Rotation and Orientation disagree", file.string()));
      h.geometry.direction = d;
    }
  }
  if (auto v = take("anatomicalorientation"); v && v->find('?') == std::string::npos) {
    bool agrees = v->size() == 3;
    for (int axis = 0; agrees && axis < 3; ++axis) {
      glm::dvec3 letter;
      if (!orientation_letter((*v)[axis], letter)) {
        agrees = false;
        break;
      }
      // The letter names the closest anatomical axis, so compare with the dominant direction component.
      const glm::dvec3& d = h.geometry.direction[axis];
      agrees = glm::dot(letter, d) > 0.5;
    }
    if (!agrees)
      h.warnings.push_back(
          fmt::format("{}: AnatomicalOrientation {} does not match the TransformMatrix; used the "
                      "matrix (as ITK does)",
                      file.string(), *v));
  }

  const std::string data = require("elementdatafile", "ElementDataFile");
  if (data == "LOCAL" || to_lower(data) == "local") {
    h.local = true;
    h.data_file = file;
  } else if (to_lower(data).rfind("list", 0) == 0 || data.find('%') != std::string::npos ||
             data.find(' ') != std::string::npos) {
    throw InvalidInputError(
        fmt::format("{}: ElementDataFile is \"{}\"; a volume split over several data files is not "
                    "supported, give one data file or LOCAL",
                    file.string(), data));
  } else {
    h.data_file = detached_data_file(file, data, "ElementDataFile", allow_data_outside_header_folder);
  }
  for (const auto& [norm, value] : values)
    if (!ignored_keys.count(norm))
      h.warnings.push_back(fmt::format("{}: unknown MetaImage key {} ignored", file.string(), written[norm]));
  check_geometry(file, h.geometry);
  return h;
}

namespace {

struct DataLocation {
  std::uint64_t offset = 0;
  std::uint64_t file_bytes = 0;
  std::uint64_t compressed_bytes = 0;  // bytes of compressed stream available
};

DataLocation locate_data(const MetaImageHeader& h, std::vector<std::string>& warnings) {
  DataLocation loc;
  loc.file_bytes = file_size_of(h.data_file);
  std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * bytes_per_voxel(h.type);
  loc.offset = h.local ? h.data_offset : 0;
  if (h.header_size == -1) {
    if (loc.file_bytes < loc.offset + stored)
      throw InvalidInputError(
          fmt::format("{}: file is truncated: DimSize and ElementType declare {} bytes of voxel data "
                      "but the file holds {}",
                      h.data_file.string(), stored, loc.file_bytes - loc.offset));
    loc.offset = loc.file_bytes - stored;
    return loc;
  }
  loc.offset += static_cast<std::uint64_t>(h.header_size);
  const std::uint64_t available = loc.file_bytes > loc.offset ? loc.file_bytes - loc.offset : 0;
  if (!h.compressed) {
    std::uint64_t slice = static_cast<std::uint64_t>(h.geometry.dims[0] * h.geometry.dims[1]) * bytes_per_voxel(h.type);
    check_raw_data_size(h.data_file, loc.file_bytes, loc.offset, stored, slice, "DimSize × ElementType", warnings);
    return loc;
  }
  if (available == 0)
    throw InvalidInputError(fmt::format("{}: file is truncated: no compressed data after byte {} (file size {})",
                                        h.data_file.string(), loc.offset, loc.file_bytes));
  loc.compressed_bytes = available;
  if (h.compressed_size > 0) {
    if (static_cast<std::uint64_t>(h.compressed_size) > available)
      throw InvalidInputError(
          fmt::format("{}: file is truncated: CompressedDataSize is {} bytes but the file holds {} after "
                      "byte {}",
                      h.data_file.string(), h.compressed_size, available, loc.offset));
    loc.compressed_bytes = static_cast<std::uint64_t>(h.compressed_size);
  }
  return loc;
}

VolumeHeader to_volume_header(const MetaImageHeader& h, const DataLocation& loc, const ReadOptions& options) {
  VolumeHeader v;
  v.path = h.header_file;
  v.format = VolumeFormat::metaimage;
  v.geometry = h.geometry;
  apply_spacing_option(v.geometry, options);
  v.scalar_type = to_string(h.type);
  v.bytes_per_voxel = bytes_per_voxel(h.type);
  v.compressed = h.compressed;
  v.file_bytes = loc.file_bytes > loc.offset ? loc.file_bytes - loc.offset : 0;
  v.files = {h.data_file};
  apply_rescale_options(v, options);
  v.description = fmt::format("MetaImage {} {}×{}×{}{}", h.element_type, h.geometry.dims[0], h.geometry.dims[1],
                              h.geometry.dims[2], h.compressed ? " zlib" : "");
  return v;
}

}  // namespace

VolumeHeader read_metaimage_header(const std::filesystem::path& file, const ReadOptions& options) {
  MetaImageHeader h = parse_metaimage_header(file, options.allow_data_outside_header_folder);
  std::vector<std::string> warnings;
  return to_volume_header(h, locate_data(h, warnings), options);
}

ReadResult read_metaimage(const std::filesystem::path& file, const ReadOptions& options,
                          const ProgressCallback& progress) {
  MetaImageHeader h = parse_metaimage_header(file, options.allow_data_outside_header_folder);
  ReadResult result;
  result.warnings = h.warnings;
  DataLocation loc = locate_data(h, result.warnings);
  result.header = to_volume_header(h, loc, options);
  check_geometry(file, result.header.geometry);
  check_read_memory(result.header, options);

  result.volume = allocate_volume(result.header.geometry);
  const int bpv = bytes_per_voxel(h.type);
  VoxelSink sink(static_cast<std::uint64_t>(h.geometry.voxel_count()), bpv,
                 hu_converter(result.volume, h.type, h.big_endian && bpv > 1, result.header.rescale_slope,
                              result.header.rescale_intercept, h.data_file),
                 progress, h.data_file);
  std::ifstream in = open_binary(h.data_file);
  in.seekg(static_cast<std::streamoff>(loc.offset));
  if (!h.compressed) {
    read_raw_into(in, sink.stored_bytes(), sink, h.data_file, loc.offset);
  } else {
    inflate_exactly(
        in, loc.compressed_bytes, sink.stored_bytes(),
        [&sink](const unsigned char* d, std::size_t n) { sink.consume(d, n); }, h.data_file,
        fmt::format("DimSize {} {} {} × {}", h.geometry.dims[0], h.geometry.dims[1], h.geometry.dims[2],
                    h.element_type));
  }
  return result;
}

}  // namespace ivorybill::io
