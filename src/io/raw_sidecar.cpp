#include "io/raw_sidecar.h"

#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text.h"
#include "io/reader_support.h"

namespace ivorybill::io {
namespace {

using nlohmann::json;

const std::vector<std::string> known_keys = {"dims",         "spacing",       "origin",
                                             "direction",    "scalar_type",   "endian",
                                             "header_bytes", "rescale_slope", "rescale_intercept"};
const std::vector<std::string> scalar_names = {"int8",  "uint8",  "int16",   "uint16",
                                               "int32", "uint32", "float32", "float64"};

std::string type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    default:
      return "a number";
  }
}

std::vector<double> numbers(const json& j, std::size_t count, const std::filesystem::path& file,
                            const std::string& key) {
  if (!j.is_array() || j.size() != count)
    throw InvalidInputError(fmt::format("{}: \"{}\" is {} ({}); it must be an array of {} numbers", file.string(), key,
                                        type_name(j), j.dump(), count));
  std::vector<double> out;
  for (std::size_t n = 0; n < count; ++n) {
    if (!j[n].is_number())
      throw InvalidInputError(fmt::format("{}: \"{}\"[{}] is {} ({}); it must be a number", file.string(), key, n,
                                          type_name(j[n]), j[n].dump()));
    out.push_back(j[n].get<double>());
  }
  return out;
}

double number(const json& j, const std::filesystem::path& file, const std::string& key) {
  if (!j.is_number())
    throw InvalidInputError(
        fmt::format("{}: \"{}\" is {} ({}); it must be a number", file.string(), key, type_name(j), j.dump()));
  return j.get<double>();
}

std::string text(const json& j, const std::filesystem::path& file, const std::string& key) {
  if (!j.is_string())
    throw InvalidInputError(
        fmt::format("{}: \"{}\" is {} ({}); it must be a string", file.string(), key, type_name(j), j.dump()));
  return j.get<std::string>();
}

}  // namespace

std::optional<std::filesystem::path> find_raw_sidecar(const std::filesystem::path& raw_file) {
  std::filesystem::path a = raw_file;
  a += ".json";
  if (std::filesystem::is_regular_file(a)) return a;
  std::filesystem::path b = raw_file;
  b.replace_extension(".json");
  if (std::filesystem::is_regular_file(b)) return b;
  return std::nullopt;
}

RawSidecar parse_raw_sidecar(const std::filesystem::path& raw_file, const ReadOptions& options) {
  RawSidecar s;
  s.raw_file = raw_file;
  auto sidecar = find_raw_sidecar(raw_file);
  if (!sidecar) {
    std::filesystem::path b = raw_file;
    b.replace_extension(".json");
    throw IOError(fmt::format("{}: no JSON sidecar describes this raw file (looked for {}.json and {})",
                              raw_file.string(), raw_file.filename().string(), b.filename().string()));
  }
  s.json_file = *sidecar;
  const std::filesystem::path& file = s.json_file;
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond a double (1e999)
    throw InvalidInputError(fmt::format("{}: not valid JSON: {}", file.string(), e.what()));
  }
  if (!j.is_object())
    throw InvalidInputError(
        fmt::format("{}: the sidecar must be a JSON object, it is {}", file.string(), type_name(j)));
  for (const auto& [key, value] : j.items()) {
    if (std::find(known_keys.begin(), known_keys.end(), key) == known_keys.end()) {
      std::string near = nearest_word(key, known_keys);
      throw InvalidInputError(fmt::format("{}: unknown key \"{}\"{}; valid keys are {}", file.string(), key,
                                          near.empty() ? "" : fmt::format(" (did you mean \"{}\"?)", near),
                                          join_alternatives(known_keys, " and ")));
    }
  }
  if (!j.contains("dims")) throw InvalidInputError(fmt::format("{}: the key \"dims\" is required", file.string()));
  auto dims = numbers(j["dims"], 3, file, "dims");
  for (int a = 0; a < 3; ++a) {
    if (dims[a] != std::floor(dims[a]) || dims[a] < 1 || dims[a] > 9e18)
      throw InvalidInputError(
          fmt::format("{}: \"dims\"[{}] is {}; dims must be positive integers", file.string(), a, dims[a]));
    s.geometry.dims[a] = static_cast<std::int64_t>(dims[a]);
  }
  if (!j.contains("scalar_type"))
    throw InvalidInputError(
        fmt::format("{}: the key \"scalar_type\" is required ({})", file.string(), join_alternatives(scalar_names)));
  const std::string type = text(j["scalar_type"], file, "scalar_type");
  auto it = std::find(scalar_names.begin(), scalar_names.end(), type);
  if (it == scalar_names.end()) {
    std::string near = nearest_word(type, scalar_names);
    throw InvalidInputError(fmt::format("{}: \"scalar_type\" is \"{}\"{}; it must be {}", file.string(), type,
                                        near.empty() ? "" : fmt::format(" (did you mean \"{}\"?)", near),
                                        join_alternatives(scalar_names)));
  }
  s.type = static_cast<ScalarType>(it - scalar_names.begin());
  checked_voxel_bytes(file, "dims", s.geometry.dims, bytes_per_voxel(s.type));

  if (j.contains("spacing")) {
    auto v = numbers(j["spacing"], 3, file, "spacing");
    s.geometry.spacing = {v[0], v[1], v[2]};
  } else if (!options.spacing) {
    throw InvalidInputError(
        fmt::format("{}: the key \"spacing\" (mm) is required unless load.spacing is given", file.string()));
  }
  if (j.contains("origin")) {
    auto v = numbers(j["origin"], 3, file, "origin");
    s.geometry.origin = {v[0], v[1], v[2]};
  }
  if (j.contains("direction")) {
    auto v = numbers(j["direction"], 9, file, "direction");
    for (int a = 0; a < 3; ++a) s.geometry.direction[a] = glm::dvec3(v[3 * a], v[3 * a + 1], v[3 * a + 2]);
  }
  if (j.contains("endian")) {
    std::string e = text(j["endian"], file, "endian");
    if (e == "big")
      s.big_endian = true;
    else if (e != "little")
      throw InvalidInputError(
          fmt::format("{}: \"endian\" is \"{}\"; it must be \"little\" or \"big\"", file.string(), e));
  }
  if (j.contains("header_bytes")) {
    double hb = number(j["header_bytes"], file, "header_bytes");
    if (hb < 0 || hb != std::floor(hb) || hb > 9e18)
      throw InvalidInputError(fmt::format("{}: \"header_bytes\" is {}; it must be an integer >= 0", file.string(), hb));
    s.header_bytes = static_cast<std::uint64_t>(hb);
  }
  if (j.contains("rescale_slope")) s.rescale_slope = number(j["rescale_slope"], file, "rescale_slope");
  if (j.contains("rescale_intercept")) s.rescale_intercept = number(j["rescale_intercept"], file, "rescale_intercept");
  if (s.rescale_slope && !(std::isfinite(*s.rescale_slope) && *s.rescale_slope != 0))
    throw InvalidInputError(
        fmt::format("{}: \"rescale_slope\" is {}; it must be finite and non-zero", file.string(), *s.rescale_slope));
  check_geometry(file, s.geometry);
  return s;
}

namespace {

VolumeHeader to_volume_header(const RawSidecar& s, std::uint64_t file_bytes, const ReadOptions& options) {
  VolumeHeader v;
  v.path = s.raw_file;
  v.format = VolumeFormat::raw;
  v.geometry = s.geometry;
  apply_spacing_option(v.geometry, options);
  v.scalar_type = to_string(s.type);
  v.bytes_per_voxel = bytes_per_voxel(s.type);
  v.file_bytes = file_bytes;
  v.files = {s.raw_file};
  apply_rescale_options(v, options);
  if (s.rescale_slope) v.rescale_slope = *s.rescale_slope;
  if (s.rescale_intercept) v.rescale_intercept = *s.rescale_intercept;
  keep_stored_values_if_asked(v, options);
  v.description = fmt::format("raw {} {}×{}×{} ({})", v.scalar_type, s.geometry.dims[0], s.geometry.dims[1],
                              s.geometry.dims[2], s.json_file.filename().string());
  return v;
}

std::uint64_t checked_size(const RawSidecar& s, std::vector<std::string>& warnings) {
  const std::uint64_t size = file_size_of(s.raw_file);
  const int bpv = bytes_per_voxel(s.type);
  const std::uint64_t stored = static_cast<std::uint64_t>(s.geometry.voxel_count()) * bpv;
  const std::uint64_t slice = static_cast<std::uint64_t>(s.geometry.dims[0] * s.geometry.dims[1]) * bpv;
  check_raw_data_size(s.raw_file, size, s.header_bytes, stored, slice,
                      fmt::format("{} (dims × scalar_type)", s.json_file.filename().string()), warnings);
  return size;
}

}  // namespace

VolumeHeader read_raw_header(const std::filesystem::path& raw_file, const ReadOptions& options) {
  RawSidecar s = parse_raw_sidecar(raw_file, options);
  std::vector<std::string> warnings;
  return to_volume_header(s, checked_size(s, warnings), options);
}

ReadResult read_raw(const std::filesystem::path& raw_file, const ReadOptions& options,
                    const ProgressCallback& progress) {
  RawSidecar s = parse_raw_sidecar(raw_file, options);
  ReadResult result;
  result.header = to_volume_header(s, checked_size(s, result.warnings), options);
  check_geometry(s.json_file, result.header.geometry);
  check_read_memory(result.header, options);
  result.volume = allocate_volume(result.header.geometry);
  const int bpv = bytes_per_voxel(s.type);
  VoxelSink sink(static_cast<std::uint64_t>(s.geometry.voxel_count()), bpv,
                 hu_converter(result.volume, s.type, s.big_endian && bpv > 1, result.header.rescale_slope,
                              result.header.rescale_intercept, raw_file),
                 progress, raw_file);
  std::ifstream in = open_binary(raw_file);
  in.seekg(static_cast<std::streamoff>(s.header_bytes));
  read_raw_into(in, sink.stored_bytes(), sink, raw_file, s.header_bytes);
  return result;
}

}  // namespace ivorybill::io
