// Stage `load`: the pipeline's input (file, folder or pattern) -> "volume" in HU. Values that are not HU
// (a missing intercept, a micro-CT stack of raw grey values) are calibrated from the scan's own histogram
// unless told otherwise (option `calibrate`; volume/hu_calibration.h, docs/hu_calibration.md).
#include <fmt/format.h>

#include "core/error.h"
#include "io/stored_value_read.h"
#include "pipeline/stages/stages.h"
#include "volume/hu_calibration.h"

namespace ivorybill::pipeline::stages {
namespace {

io::ReadOptions read_options(const ResolvedOptions& o) {
  io::ReadOptions r;
  r.format = io::parse_volume_format(o.text("format"));
  r.series_uid = o.text("series_uid");
  if (o.has("spacing")) r.spacing = o.triplet("spacing");
  if (o.has("rescale_slope")) r.rescale_slope = o.number("rescale_slope");
  if (o.has("rescale_intercept")) r.rescale_intercept = o.number("rescale_intercept");
  r.allow_data_outside_header_folder = o.boolean("allow_data_outside_header_folder");
  return r;
}

volume::HuCalibrationRequest calibration_request(const ResolvedOptions& o) {
  volume::HuCalibrationRequest r;
  if (o.is_fields("calibrate")) {
    const NumberFields& f = o.fields("calibrate");
    r.mode = volume::CalibrationMode::two_point;
    r.air_value = f.at("air");
    r.tissue_value = f.at("tissue");
    if (!(r.air_value < r.tissue_value))
      throw ConfigError(fmt::format(
          "stages.load.calibrate: air {:g} must be below tissue {:g}; the two points map air to −1000 HU and soft "
          "tissue to +60 HU, and a scan whose air is brighter than its tissue (inverted contrast) is not supported",
          r.air_value, r.tissue_value));
    return r;
  }
  r.mode = o.text("calibrate") == "none" ? volume::CalibrationMode::none : volume::CalibrationMode::automatic;
  return r;
}

nlohmann::json geometry_json(const ImageGeometry& g) {
  const glm::dmat3& d = g.direction;
  return {{"dims", {g.dims[0], g.dims[1], g.dims[2]}},
          {"spacing_mm", {g.spacing.x, g.spacing.y, g.spacing.z}},
          {"origin_mm_lps", {g.origin.x, g.origin.y, g.origin.z}},
          {"direction_columns_lps", {d[0][0], d[0][1], d[0][2], d[1][0], d[1][1], d[1][2], d[2][0], d[2][1], d[2][2]}},
          {"extent_mm", {g.dims[0] * g.spacing.x, g.dims[1] * g.spacing.y, g.dims[2] * g.spacing.z}}};
}

// Reads the volume and brings it to HU as `request` says; writes the calibration record into `metrics`.
io::ReadResult read_in_hu(StageContext& c, const volume::HuCalibrationRequest& request, nlohmann::json& metrics) {
  if (request.mode == volume::CalibrationMode::none) {
    io::ReadResult r = io::read_volume(c.input, read_options(c.options), c.progress);
    metrics = volume::calibrate_to_hu({}, request).to_json();
    return r;
  }
  io::StoredValueRead r = io::read_volume_values(c.input, read_options(c.options), sub_progress(c.progress, 0, 0.8));
  const volume::CodeHistogram histogram = volume::code_histogram(r.read.volume, r.value_slope(), r.value_intercept());
  volume::HuCalibration cal;
  try {
    cal = volume::calibrate_to_hu(histogram, request);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(fmt::format("{}: {}", c.input.string(), e.what()));
  }
  io::convert_values_to_hu(r, cal.slope, cal.intercept);
  report_progress(c.progress, "calibrate to HU", 1.0);
  metrics = cal.to_json();
  auto stored = [&](const std::optional<double>& v) {
    return v ? nlohmann::json(r.stored_of_value(*v)) : nlohmann::json();
  };
  // The modes and the map in stored units too: they are what a viewer of the raw file shows.
  metrics["air_stored"] = stored(cal.air_value);
  metrics["tissue_stored"] = stored(cal.tissue_value);
  metrics["stored_to_hu"] = {{"slope", r.read.header.rescale_slope}, {"intercept_hu", r.read.header.rescale_intercept}};
  metrics["file_rescale"] = {{"slope", r.file_slope}, {"intercept", r.file_intercept}};
  metrics["stored_values_kept"] = r.lossless;
  for (const auto& w : cal.warnings) c.warnings.push_back(fmt::format("{}: {}", c.input.string(), w));
  return std::move(r.read);
}

}  // namespace

StageDefinition load_stage() {
  StageDefinition s;
  s.name = "load";
  s.summary = "read the CT volume (NRRD, MetaImage, NIfTI, VTI, DICOM series, TIFF stack, raw+JSON) in HU";
  s.produces = {"volume"};
  // Reading the scan again is quicker than a cache entry of it, which is hashed on every use: on the medium
  // phantom (135 MB) a cache hit took 0.9 s and reading the raw NRRD 0.09 s.
  s.cacheable = false;
  s.options = {
      choice_option("format", "auto", {"auto", "nrrd", "metaimage", "nifti", "vti", "dicom", "tiff", "raw"},
                    "file format; auto decides from the extension or the folder's contents"),
      text_option("series_uid", "", "DICOM SeriesInstanceUID to read when the folder holds several series"),
      optional_triplet_option("spacing", 1e-4, 100.0, "mm",
                              "voxel spacing [x, y, z]; replaces the file's (required for TIFF stacks)"),
      optional_number_option("rescale_slope", -1e6, 1e6, "HU per stored unit",
                             "HU = slope * value + intercept for TIFF and raw data"),
      optional_number_option("rescale_intercept", -1e6, 1e6, "HU",
                             "HU = slope * value + intercept for TIFF and raw data"),
      choice_or_fields_option("calibrate", "auto", {"auto", "none"}, {"air", "tissue"}, -1e9, 1e9, "",
                              "auto: values that are not HU are calibrated from the histogram's air and soft-tissue "
                              "peaks (-1000 and +60 HU); none: values taken as they are; {air: V, tissue: V}: those "
                              "two values (after the file's rescale) are air and soft tissue"),
      boolean_option("allow_data_outside_header_folder", false,
                     "let a NRRD .nhdr or MetaImage .mhd header read a data file outside its own folder (\"..\", an "
                     "absolute path or a symlink out); off, such a header is refused"),
  };
  s.estimate = [](EstimateContext& c) {
    calibration_request(c.options);  // two points in the wrong order are refused before any work
    c.header = io::read_volume_header(c.input, read_options(c.options));
    return MemoryEstimate{io::estimate_read_peak_bytes(*c.header),
                          static_cast<std::uint64_t>(c.header->geometry.voxel_count()) * sizeof(std::int16_t)};
  };
  s.run = [](StageContext& c) {
    const volume::HuCalibrationRequest request = calibration_request(c.options);
    nlohmann::json calibration;
    io::ReadResult r = read_in_hu(c, request, calibration);
    c.metrics["format"] = io::to_string(r.header.format);
    c.metrics["stored_type"] = r.header.scalar_type;
    c.metrics["files"] = r.header.files.size();
    c.metrics["file_bytes"] = r.header.file_bytes;
    c.metrics["description"] = r.header.description;
    c.metrics["rescale"] = {{"slope", r.header.rescale_slope}, {"intercept_hu", r.header.rescale_intercept}};
    c.metrics["calibration"] = calibration;
    c.metrics["geometry"] = geometry_json(r.volume.geometry);
    c.metrics["frame"] = "LPS";
    for (auto& w : r.warnings) c.warnings.push_back(w);
    c.artifacts.put("volume", std::move(r.volume));
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
