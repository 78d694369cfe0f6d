#include "io/volume_reader.h"

#include <algorithm>
#include <fstream>

#include <fmt/format.h>

#include "core/error.h"
#include "core/text.h"
#include "io/dicom_series.h"
#include "io/metaimage.h"
#include "io/nifti.h"
#include "io/nrrd.h"
#include "io/raw_sidecar.h"
#include "io/reader_support.h"
#include "io/tiff_stack.h"
#include "io/vti.h"

namespace ivorybill::io {
namespace {

const std::vector<std::string> format_names = {"auto", "nrrd", "metaimage", "nifti", "vti", "dicom", "tiff", "raw"};

// The first `n` bytes of a file (fewer when it is shorter).
std::string file_prefix(const std::filesystem::path& file, std::size_t n) {
  std::ifstream in(file, std::ios::binary);
  std::string bytes(n, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(n));
  bytes.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return bytes;
}

bool is_dicom_file(const std::filesystem::path& file) {
  std::string p = file_prefix(file, 132);
  return p.size() == 132 && p.compare(128, 4, "DICM") == 0;
}

bool is_tiff_name(const std::filesystem::path& file) { return has_suffix(file, ".tif") || has_suffix(file, ".tiff"); }

VolumeFormat detect_folder(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
    if (entry.is_regular_file()) files.push_back(entry.path());
  if (ec) throw IOError(fmt::format("cannot list {}: {}", folder.string(), ec.message()));
  std::sort(files.begin(), files.end());
  // A handful of files is enough to recognise a series; reading 132 bytes of each keeps this fast for
  // folders of thousands of slices.
  int looked = 0;
  for (const auto& f : files) {
    if (is_tiff_name(f)) continue;
    if (is_dicom_file(f)) return VolumeFormat::dicom;
    if (++looked == 16) break;
  }
  if (std::any_of(files.begin(), files.end(), is_tiff_name)) return VolumeFormat::tiff;
  throw InvalidInputError(
      fmt::format("{}: the folder holds neither DICOM files (\"DICM\" at byte 128) nor .tif/.tiff "
                  "slices ({} files looked at); give load.format if the files are DICOM without a "
                  "preamble",
                  folder.string(), files.size()));
}

// Recognises a file of unknown extension by its first bytes.
std::optional<VolumeFormat> sniff(const std::filesystem::path& file) {
  const std::string p = file_prefix(file, 348);
  if (p.rfind("NRRD000", 0) == 0) return VolumeFormat::nrrd;
  if (p.rfind("ObjectType", 0) == 0 || p.rfind("NDims", 0) == 0) return VolumeFormat::metaimage;
  if (p.size() == 348 && p.compare(344, 3, "n+1") == 0) return VolumeFormat::nifti;
  if (p.find("<VTKFile") != std::string::npos && p.find("ImageData") != std::string::npos) return VolumeFormat::vti;
  return std::nullopt;
}

}  // namespace

std::string to_string(VolumeFormat format) {
  switch (format) {
    case VolumeFormat::automatic:
      return "auto";
    case VolumeFormat::nrrd:
      return "nrrd";
    case VolumeFormat::metaimage:
      return "metaimage";
    case VolumeFormat::nifti:
      return "nifti";
    case VolumeFormat::vti:
      return "vti";
    case VolumeFormat::dicom:
      return "dicom";
    case VolumeFormat::tiff:
      return "tiff";
    case VolumeFormat::raw:
      return "raw";
  }
  return "?";
}

VolumeFormat parse_volume_format(const std::string& name) {
  auto it = std::find(format_names.begin(), format_names.end(), name);
  if (it != format_names.end()) return static_cast<VolumeFormat>(it - format_names.begin());
  std::string near = nearest_word(name, format_names);
  throw ConfigError(fmt::format("volume format \"{}\" is unknown{}; it must be {}", name,
                                near.empty() ? "" : fmt::format(" (did you mean \"{}\"?)", near),
                                join_alternatives(format_names)));
}

VolumeFormat detect_volume_format(const std::filesystem::path& path) {
  // A printf pattern names TIFF slices that need not exist under that exact name.
  if (path.string().find('%') != std::string::npos) return VolumeFormat::tiff;
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw IOError(fmt::format("{} does not exist", path.string()));
  if (std::filesystem::is_directory(status)) return detect_folder(path);

  if (has_suffix(path, ".nrrd") || has_suffix(path, ".nhdr")) return VolumeFormat::nrrd;
  if (has_suffix(path, ".mha") || has_suffix(path, ".mhd")) return VolumeFormat::metaimage;
  if (has_suffix(path, ".nii") || has_suffix(path, ".nii.gz")) return VolumeFormat::nifti;
  if (has_suffix(path, ".vti")) return VolumeFormat::vti;
  if (is_tiff_name(path)) return VolumeFormat::tiff;
  if (has_suffix(path, ".raw") || has_suffix(path, ".bin")) {
    if (find_raw_sidecar(path)) return VolumeFormat::raw;
    std::filesystem::path b = path;
    b.replace_extension(".json");
    throw InvalidInputError(fmt::format("{}: a raw file needs a JSON sidecar describing it (looked for {}.json and {})",
                                        path.string(), path.filename().string(), b.filename().string()));
  }
  if (has_suffix(path, ".dcm") || is_dicom_file(path))
    throw InvalidInputError(fmt::format("{} is one DICOM file; name the folder that holds the series ({})",
                                        path.string(), path.parent_path().string()));
  if (auto f = sniff(path)) return *f;
  throw InvalidInputError(
      fmt::format("{}: cannot tell the volume format from the name or the first bytes; supported are "
                  ".nrrd/.nhdr, .mha/.mhd, .nii/.nii.gz, .vti, .raw/.bin with a JSON sidecar, a DICOM "
                  "folder and a TIFF folder or %d pattern (or set load.format)",
                  path.string()));
}

VolumeHeader read_volume_header(const std::filesystem::path& path, const ReadOptions& options) {
  const VolumeFormat format = options.format == VolumeFormat::automatic ? detect_volume_format(path) : options.format;
  switch (format) {
    case VolumeFormat::nrrd:
      return read_nrrd_header(path, options);
    case VolumeFormat::metaimage:
      return read_metaimage_header(path, options);
    case VolumeFormat::nifti:
      return read_nifti_header(path, options);
    case VolumeFormat::vti:
      return read_vti_header(path, options);
    case VolumeFormat::raw:
      return read_raw_header(path, options);
    case VolumeFormat::dicom:
      return read_dicom_series_header(path, options);
    case VolumeFormat::tiff:
      return read_tiff_stack_header(path, options);
    case VolumeFormat::automatic:
      break;
  }
  throw Error("read_volume_header: no format");
}

std::uint64_t estimate_read_peak_bytes(const VolumeHeader& header) {
  const auto& d = header.geometry.dims;
  const std::uint64_t voxels = static_cast<std::uint64_t>(std::max<std::int64_t>(header.geometry.voxel_count(), 0));
  const std::uint64_t slice = static_cast<std::uint64_t>(std::max<std::int64_t>(d[0] * d[1], 0)) *
                              static_cast<std::uint64_t>(header.bytes_per_voxel);
  switch (header.format) {
    case VolumeFormat::vti:
      return vti_read_peak_bytes(header);
    // One decoded slice plus the library's copy of it (GDCM's pixel buffer, libtiff's strips), as the
    // DICOM and TIFF readers budget it.
    case VolumeFormat::dicom:
    case VolumeFormat::tiff:
      return voxels * 2 + 2 * slice;
    default:
      return streamed_read_peak_bytes(voxels, std::max(header.bytes_per_voxel, 1), header.compressed);
  }
}

ReadResult read_volume(const std::filesystem::path& path, const ReadOptions& options,
                       const ProgressCallback& progress) {
  const VolumeFormat format = options.format == VolumeFormat::automatic ? detect_volume_format(path) : options.format;
  // Each reader checks sizes and memory itself before it allocates.
  switch (format) {
    case VolumeFormat::nrrd:
      return read_nrrd(path, options, progress);
    case VolumeFormat::metaimage:
      return read_metaimage(path, options, progress);
    case VolumeFormat::nifti:
      return read_nifti(path, options, progress);
    case VolumeFormat::vti:
      return read_vti(path, options, progress);
    case VolumeFormat::raw:
      return read_raw(path, options, progress);
    case VolumeFormat::dicom:
      return read_dicom_series(path, options, progress);
    case VolumeFormat::tiff:
      return read_tiff_stack(path, options, progress);
    case VolumeFormat::automatic:
      break;
  }
  throw Error("read_volume: no format");
}

}  // namespace ivorybill::io
