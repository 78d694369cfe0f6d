#include "io/voxel_conversion.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"
#include "core/memory.h"

namespace ivorybill::io {

int bytes_per_voxel(ScalarType type) {
  switch (type) {
    case ScalarType::int8:
    case ScalarType::uint8:
      return 1;
    case ScalarType::int16:
    case ScalarType::uint16:
      return 2;
    case ScalarType::int32:
    case ScalarType::uint32:
    case ScalarType::float32:
      return 4;
    case ScalarType::float64:
      return 8;
  }
  return 0;
}

std::string to_string(ScalarType type) {
  switch (type) {
    case ScalarType::int8:
      return "int8";
    case ScalarType::uint8:
      return "uint8";
    case ScalarType::int16:
      return "int16";
    case ScalarType::uint16:
      return "uint16";
    case ScalarType::int32:
      return "int32";
    case ScalarType::uint32:
      return "uint32";
    case ScalarType::float32:
      return "float32";
    case ScalarType::float64:
      return "float64";
  }
  return "?";
}

std::uint64_t checked_voxel_bytes(const std::filesystem::path& file, const std::string& field,
                                  const std::array<std::int64_t, 3>& dims, int bpv) {
  constexpr std::int64_t max_axis = 65536;
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1 || dims[a] > max_axis)
      throw InvalidInputError(fmt::format("{}: {} axis {} is {}; each axis must be between 1 and {}", file.string(),
                                          field, a, dims[a], max_axis));
  }
  // Each factor is <= 2^16 and bpv <= 8, so the product is < 2^51: no overflow in 64 bits.
  return static_cast<std::uint64_t>(dims[0]) * static_cast<std::uint64_t>(dims[1]) *
         static_cast<std::uint64_t>(dims[2]) * static_cast<std::uint64_t>(bpv);
}

void check_memory_for(const std::filesystem::path& file, std::uint64_t bytes, std::uint64_t limit) {
  std::uint64_t available = limit ? limit : available_memory_bytes();
  if (bytes > available)
    throw ResourceError(fmt::format("{}: reading this volume needs {} of memory but only {} is available",
                                    file.string(), format_bytes(bytes), format_bytes(available)));
}

void check_geometry(const std::filesystem::path& file, const ImageGeometry& g) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(g.spacing[a]) || g.spacing[a] <= 0)
      throw InvalidInputError(
          fmt::format("{}: spacing along axis {} is {} mm; it must be finite and > 0", file.string(), a, g.spacing[a]));
    if (!std::isfinite(g.origin[a]))
      throw InvalidInputError(
          fmt::format("{}: origin coordinate {} is {}; it must be finite", file.string(), a, g.origin[a]));
  }
  glm::dmat3 should_be_identity = glm::transpose(g.direction) * g.direction;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (!(std::abs(should_be_identity[c][r] - (c == r ? 1.0 : 0.0)) < 1e-3))
        throw InvalidInputError(
            fmt::format("{}: the direction matrix is not orthonormal (column {} · column {} = {:.4f})", file.string(),
                        c, r, should_be_identity[c][r]));
}

namespace {

template <class T>
T load(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <class T>
void convert(const unsigned char* src, bool swap, std::size_t count, double slope, double intercept, std::int16_t* dst,
             const std::filesystem::path& file, std::size_t first_index) {
  constexpr double lo = std::numeric_limits<std::int16_t>::min(), hi = std::numeric_limits<std::int16_t>::max();
  const bool identity = slope == 1.0 && intercept == 0.0;
  for (std::size_t n = 0; n < count; ++n) {
    T raw = load<T>(src + n * sizeof(T), swap);
    if constexpr (std::is_same_v<T, std::int16_t>) {
      if (identity) {
        dst[n] = raw;
        continue;
      }
    }
    double v = static_cast<double>(raw);
    if (!std::isfinite(v))
      throw InvalidInputError(
          fmt::format("{}: voxel {} is {}; CT voxels must be finite numbers", file.string(), first_index + n, v));
    double hu = std::nearbyint(slope * v + intercept);
    if (hu < lo || hu > hi)
      throw InvalidInputError(fmt::format(
          "{}: voxel {} holds {} which maps to {} HU (slope {}, intercept {}); HU must lie within {} ... {} — "
          "if the file is not in HU, let load.calibrate calibrate it (auto, or two points) or set "
          "load.rescale_slope / load.rescale_intercept",
          file.string(), first_index + n, v, hu, slope, intercept, lo, hi));
    dst[n] = static_cast<std::int16_t>(hu);
  }
}

}  // namespace

void convert_to_hu(const void* src, ScalarType type, bool swap, std::size_t count, double slope, double intercept,
                   std::int16_t* dst, const std::filesystem::path& file, std::size_t first_index) {
  const auto* s = static_cast<const unsigned char*>(src);
  switch (type) {
    case ScalarType::int8:
      return convert<std::int8_t>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::uint8:
      return convert<std::uint8_t>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::int16:
      return convert<std::int16_t>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::uint16:
      return convert<std::uint16_t>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::int32:
      return convert<std::int32_t>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::uint32:
      return convert<std::uint32_t>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::float32:
      return convert<float>(s, swap, count, slope, intercept, dst, file, first_index);
    case ScalarType::float64:
      return convert<double>(s, swap, count, slope, intercept, dst, file, first_index);
  }
}

}  // namespace ivorybill::io
