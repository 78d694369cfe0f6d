#include "io/nifti.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "core/error.h"
#include "io/gzip.h"
#include "io/reader_support.h"

namespace ivorybill::io {
namespace {

constexpr std::size_t header_bytes = 348;  // NIfTI-1 sizeof_hdr

// Field reader over the raw 348 bytes, swapping when the header is in the other byte order.
class Fields {
 public:
  Fields(const std::string& bytes, bool swap) : b_(bytes), swap_(swap) {}
  template <class T>
  T at(std::size_t offset) const {
    unsigned char tmp[sizeof(T)];
    std::memcpy(tmp, b_.data() + offset, sizeof(T));
    if (swap_)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(tmp[i], tmp[sizeof(T) - 1 - i]);
    T v;
    std::memcpy(&v, tmp, sizeof(T));
    return v;
  }
  std::int16_t i16(std::size_t o) const { return at<std::int16_t>(o); }
  double f32(std::size_t o) const { return at<float>(o); }

 private:
  const std::string& b_;
  bool swap_;
};

bool datatype_to_scalar(int code, ScalarType& type) {
  // nifti1.h DT_* codes.
  switch (code) {
    case 2:
      type = ScalarType::uint8;
      return true;  // DT_UINT8
    case 4:
      type = ScalarType::int16;
      return true;  // DT_INT16
    case 8:
      type = ScalarType::int32;
      return true;  // DT_INT32
    case 16:
      type = ScalarType::float32;
      return true;  // DT_FLOAT32
    case 64:
      type = ScalarType::float64;
      return true;  // DT_FLOAT64
    case 256:
      type = ScalarType::int8;
      return true;  // DT_INT8
    case 512:
      type = ScalarType::uint16;
      return true;  // DT_UINT16
    case 768:
      type = ScalarType::uint32;
      return true;  // DT_UINT32
  }
  return false;
}

bool orthonormal(const glm::dmat3& d) {
  glm::dmat3 i = glm::transpose(d) * d;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (!(std::abs(i[c][r] - (c == r ? 1.0 : 0.0)) < 1e-3)) return false;
  return true;
}

// Geometry from a 3x3 RAS matrix whose columns are the voxel steps (mm) and a RAS translation.
bool geometry_from_affine(const glm::dmat3& steps, const glm::dvec3& t, ImageGeometry& g) {
  const glm::dmat3 ras_to_lps(glm::dvec3(-1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1));
  for (int a = 0; a < 3; ++a) {
    double len = glm::length(steps[a]);
    if (!(len > 0) || !std::isfinite(len)) return false;
    g.spacing[a] = len;
    g.direction[a] = ras_to_lps * (steps[a] / len);
  }
  g.origin = ras_to_lps * t;
  return orthonormal(g.direction);
}

}  // namespace

NiftiHeader parse_nifti_header(const std::filesystem::path& file) {
  NiftiHeader h;
  h.file = file;
  const std::uint64_t size = file_size_of(file);
  if (size == 0)
    throw InvalidInputError(
        fmt::format("{}: file is empty (0 bytes); a NIfTI-1 file has a 348-byte header", file.string()));
  std::ifstream in = open_binary(file);
  std::string bytes(2, '\0');
  in.read(bytes.data(), 2);
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  in.clear();
  in.seekg(0);
  h.gzip = looks_like_gzip(bytes);
  if (h.gzip) {
    bytes = inflate_prefix(in, header_bytes, file);
  } else {
    bytes.assign(header_bytes, '\0');
    in.read(bytes.data(), header_bytes);
    bytes.resize(static_cast<std::size_t>(in.gcount()));
  }
  if (bytes.size() < header_bytes)
    throw InvalidInputError(fmt::format("{}: file is truncated: a NIfTI-1 header is {} bytes but the {} holds only {}",
                                        file.string(), header_bytes, h.gzip ? "decompressed stream" : "file",
                                        bytes.size()));

  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, bytes.data(), 4);
  if (sizeof_hdr != 348) {
    std::int32_t swapped = static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(sizeof_hdr)));
    if (swapped == 348)
      h.swapped = true;
    else if (sizeof_hdr == 540 || swapped == 540)
      throw InvalidInputError(
          fmt::format("{}: sizeof_hdr is 540: this is a NIfTI-2 file, ivorybill reads NIfTI-1", file.string()));
    else
      throw InvalidInputError(
          fmt::format("{}: wrong magic: sizeof_hdr is {} but a NIfTI-1 header has 348", file.string(), sizeof_hdr));
  }
  const std::string magic = bytes.substr(344, 4);
  if (magic == std::string("ni1\0", 4))
    throw InvalidInputError(
        fmt::format("{}: magic is \"ni1\": a .hdr/.img pair; ivorybill reads single-file NIfTI (.nii, "
                    "magic \"n+1\")",
                    file.string()));
  if (magic != std::string("n+1\0", 4))
    throw InvalidInputError(fmt::format("{}: wrong magic: bytes 344-347 are \"{}\" but a NIfTI-1 file has \"n+1\"",
                                        file.string(), magic.substr(0, magic.find('\0'))));
  Fields f(bytes, h.swapped);

  const int ndim = f.i16(40);
  std::int64_t dim[8];
  for (int i = 0; i < 8; ++i) dim[i] = f.i16(40 + 2 * i);
  if (ndim < 3 || ndim > 7)
    throw InvalidInputError(
        fmt::format("{}: dim[0] is {}; ivorybill reads 3-D volumes (dim[0] = 3)", file.string(), ndim));
  for (int i = 4; i <= ndim; ++i)
    if (dim[i] != 1)
      throw InvalidInputError(
          fmt::format("{}: dim[0] is {} and dim[{}] is {}: a {}-D image; ivorybill reads one 3-D volume", file.string(),
                      ndim, i, dim[i], ndim));
  h.geometry.dims = {dim[1], dim[2], dim[3]};
  h.datatype = f.i16(70);
  if (!datatype_to_scalar(h.datatype, h.type))
    throw InvalidInputError(
        fmt::format("{}: datatype is {}; supported are 2 (uint8), 4 (int16), 8 (int32), 16 (float32), "
                    "64 (float64), 256 (int8), 512 (uint16) and 768 (uint32)",
                    file.string(), h.datatype));
  const int bitpix = f.i16(72);
  if (bitpix != 8 * bytes_per_voxel(h.type))
    throw InvalidInputError(fmt::format("{}: bitpix is {} but datatype {} has {} bits", file.string(), bitpix,
                                        h.datatype, 8 * bytes_per_voxel(h.type)));
  checked_voxel_bytes(file, "dim", h.geometry.dims, bytes_per_voxel(h.type));

  const double vox_offset = f.f32(108);
  if (!(vox_offset >= 352) || vox_offset != std::floor(vox_offset) || vox_offset > 1e12)
    throw InvalidInputError(fmt::format("{}: vox_offset is {}; in a single-file NIfTI-1 it must be an integer >= 352",
                                        file.string(), vox_offset));
  h.vox_offset = static_cast<std::uint64_t>(vox_offset);

  // scl_slope 0 means "no scaling" (NIfTI-1 standard, nifti1.h). NaN means the same in practice: nibabel
  // writes NaN into both fields of every image it saves unscaled, and nifti1_io reads a non-finite slope as
  // 0; refusing NaN would refuse those files, so it is read as no scaling, with a warning that names it.
  // An infinite slope, or a slope with a non-finite intercept, is no scaling anyone wrote: an error.
  const double slope = f.f32(112), inter = f.f32(116);
  if (std::isinf(slope))
    throw InvalidInputError(
        fmt::format("{}: scl_slope is {}; it must be a finite number (0 or NaN: no scaling)", file.string(), slope));
  if (std::isnan(slope)) {
    h.warnings.push_back(
        fmt::format("{}: scl_slope is NaN; read as no scaling (value = stored value), as nifti1_io "
                    "and nibabel read it; set load.rescale_slope and rescale_intercept if the "
                    "stored values are not HU",
                    file.string()));
  } else if (slope != 0.0) {
    if (!std::isfinite(inter))
      throw InvalidInputError(
          fmt::format("{}: scl_slope is {:g} but scl_inter is {}; with a slope the intercept must "
                      "be a finite number (HU = scl_slope × value + scl_inter)",
                      file.string(), slope, inter));
    h.slope = slope;
    h.intercept = inter;
  }

  // xyzt_units & 7: 1 metre, 2 mm, 3 micron; 0 (unknown) is taken as mm, as ITK and nibabel do.
  const int units = static_cast<unsigned char>(bytes[123]) & 7;
  const double to_mm = units == 1 ? 1000.0 : units == 3 ? 1e-3 : 1.0;

  double pixdim[8];
  for (int i = 0; i < 8; ++i) pixdim[i] = f.f32(76 + 4 * i);
  h.qform_code = f.i16(252);
  h.sform_code = f.i16(254);

  ImageGeometry g;
  g.dims = h.geometry.dims;
  bool done = false;
  if (h.sform_code > 0) {
    glm::dmat3 steps;
    glm::dvec3 t;
    for (int a = 0; a < 3; ++a)
      steps[a] = glm::dvec3(f.f32(280 + 4 * a), f.f32(296 + 4 * a), f.f32(312 + 4 * a)) * to_mm;
    t = glm::dvec3(f.f32(292), f.f32(308), f.f32(324)) * to_mm;
    done = geometry_from_affine(steps, t, g);
    if (!done) {
      if (h.qform_code <= 0)
        throw InvalidInputError(
            fmt::format("{}: the sform (sform_code {}) has a zero or sheared axis and there is no qform; "
                        "ivorybill needs orthogonal voxel axes",
                        file.string(), h.sform_code));
      h.warnings.push_back(fmt::format("{}: the sform is sheared or degenerate; used the qform", file.string()));
    }
  }
  if (!done && h.qform_code > 0) {
    // nifti1_io.c nifti_quatern_to_mat44: a is recovered from b, c, d; pixdim[0] (qfac) flips the k axis.
    double b = f.f32(256), c = f.f32(260), d = f.f32(264);
    double a = 1.0 - (b * b + c * c + d * d);
    if (a < 1e-7) {
      a = 1.0 / std::sqrt(b * b + c * c + d * d);
      b *= a;
      c *= a;
      d *= a;
      a = 0.0;
    } else {
      a = std::sqrt(a);
    }
    const double qfac = pixdim[0] < 0 ? -1.0 : 1.0;
    glm::dmat3 r;  // columns
    r[0] = {a * a + b * b - c * c - d * d, 2 * b * c + 2 * a * d, 2 * b * d - 2 * a * c};
    r[1] = {2 * b * c - 2 * a * d, a * a + c * c - b * b - d * d, 2 * c * d + 2 * a * b};
    r[2] = glm::dvec3{2 * b * d + 2 * a * c, 2 * c * d - 2 * a * b, a * a + d * d - c * c - b * b} * qfac;
    for (int a_ = 0; a_ < 3; ++a_) {
      if (!(pixdim[a_ + 1] > 0) || !std::isfinite(pixdim[a_ + 1]))
        throw InvalidInputError(fmt::format("{}: pixdim[{}] is {}; voxel sizes must be finite and > 0", file.string(),
                                            a_ + 1, pixdim[a_ + 1]));
      r[a_] *= pixdim[a_ + 1] * to_mm;
    }
    glm::dvec3 t = glm::dvec3(f.f32(268), f.f32(272), f.f32(276)) * to_mm;
    if (!geometry_from_affine(r, t, g))
      throw InvalidInputError(fmt::format("{}: the qform (quatern_b {}, c {}, d {}) gives no valid rotation",
                                          file.string(), f.f32(256), f.f32(260), f.f32(264)));
    done = true;
  }
  if (!done) {
    for (int a = 0; a < 3; ++a) {
      if (!(pixdim[a + 1] > 0) || !std::isfinite(pixdim[a + 1]))
        throw InvalidInputError(fmt::format("{}: pixdim[{}] is {}; voxel sizes must be finite and > 0", file.string(),
                                            a + 1, pixdim[a + 1]));
      g.spacing[a] = pixdim[a + 1] * to_mm;
    }
    // NIfTI method 1 maps i, j, k to x, y, z (RAS) scaled by pixdim; in LPS the i and j axes point -x, -y.
    g.direction = glm::dmat3(glm::dvec3(-1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1));
    h.warnings.push_back(
        fmt::format("{}: qform_code and sform_code are 0 (no orientation); assumed voxel axes along "
                    "RAS x, y, z with the origin at voxel 0",
                    file.string()));
  }
  h.geometry = g;
  check_geometry(file, h.geometry);
  return h;
}

namespace {

VolumeHeader to_volume_header(const NiftiHeader& h, std::uint64_t file_bytes, const ReadOptions& options) {
  VolumeHeader v;
  v.path = h.file;
  v.format = VolumeFormat::nifti;
  v.geometry = h.geometry;
  apply_spacing_option(v.geometry, options);
  v.scalar_type = to_string(h.type);
  v.bytes_per_voxel = bytes_per_voxel(h.type);
  v.compressed = h.gzip;
  v.file_bytes = file_bytes;
  v.files = {h.file};
  v.rescale_slope = h.slope;
  v.rescale_intercept = h.intercept;
  if (h.slope == 1.0 && h.intercept == 0.0) apply_rescale_options(v, options);
  keep_stored_values_if_asked(v, options);
  v.description = fmt::format("NIfTI-1 datatype {} {}×{}×{}{}", h.datatype, h.geometry.dims[0], h.geometry.dims[1],
                              h.geometry.dims[2], h.gzip ? " gzip" : "");
  return v;
}

}  // namespace

VolumeHeader read_nifti_header(const std::filesystem::path& file, const ReadOptions& options) {
  NiftiHeader h = parse_nifti_header(file);
  const std::uint64_t size = file_size_of(file);
  if (!h.gzip) {
    std::vector<std::string> warnings;
    std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * bytes_per_voxel(h.type);
    std::uint64_t slice = static_cast<std::uint64_t>(h.geometry.dims[0] * h.geometry.dims[1]) * bytes_per_voxel(h.type);
    check_raw_data_size(file, size, h.vox_offset, stored, slice, "dim × datatype", warnings);
  }
  return to_volume_header(h, size, options);
}

ReadResult read_nifti(const std::filesystem::path& file, const ReadOptions& options, const ProgressCallback& progress) {
  NiftiHeader h = parse_nifti_header(file);
  ReadResult result;
  result.warnings = h.warnings;
  const std::uint64_t size = file_size_of(file);
  const int bpv = bytes_per_voxel(h.type);
  const std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * bpv;
  if (!h.gzip) {
    std::uint64_t slice = static_cast<std::uint64_t>(h.geometry.dims[0] * h.geometry.dims[1]) * bpv;
    check_raw_data_size(file, size, h.vox_offset, stored, slice, "dim × datatype", result.warnings);
  }
  result.header = to_volume_header(h, size, options);
  check_geometry(file, result.header.geometry);
  check_read_memory(result.header, options);

  result.volume = allocate_volume(result.header.geometry);
  VoxelSink sink(static_cast<std::uint64_t>(h.geometry.voxel_count()), bpv,
                 hu_converter(result.volume, h.type, h.swapped && bpv > 1, result.header.rescale_slope,
                              result.header.rescale_intercept, file),
                 progress, file);
  std::ifstream in = open_binary(file);
  if (!h.gzip) {
    in.seekg(static_cast<std::streamoff>(h.vox_offset));
    read_raw_into(in, stored, sink, file, h.vox_offset);
  } else {
    sink.skip(h.vox_offset);
    inflate_exactly(
        in, size, h.vox_offset + stored, [&sink](const unsigned char* d, std::size_t n) { sink.consume(d, n); }, file,
        fmt::format("the header (vox_offset {} + dim {}×{}×{} × {} bytes)", h.vox_offset, h.geometry.dims[0],
                    h.geometry.dims[1], h.geometry.dims[2], bpv));
  }
  return result;
}

}  // namespace ivorybill::io
