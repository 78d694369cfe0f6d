// Stage `load`: the pipeline's input (file, folder or pattern) -> "volume" in HU.
#include <fmt/format.h>

#include "core/error.h"
#include "pipeline/stages/stages.h"

namespace ivorybill::pipeline::stages {
namespace {

io::ReadOptions read_options(const ResolvedOptions& o) {
  io::ReadOptions r;
  r.format = io::parse_volume_format(o.text("format"));
  r.series_uid = o.text("series_uid");
  if (o.has("spacing")) r.spacing = o.triplet("spacing");
  if (o.has("rescale_slope")) r.rescale_slope = o.number("rescale_slope");
  if (o.has("rescale_intercept")) r.rescale_intercept = o.number("rescale_intercept");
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
      optional_triplet_option("spacing", 1e-4, 100.0, "mm", "voxel spacing [x, y, z]; replaces the file's (required for TIFF stacks)"),
      optional_number_option("rescale_slope", -1e6, 1e6, "HU per stored unit", "HU = slope * value + intercept for TIFF and raw data"),
      optional_number_option("rescale_intercept", -1e6, 1e6, "HU", "HU = slope * value + intercept for TIFF and raw data"),
  };
  s.estimate = [](EstimateContext& c) {
    c.header = io::read_volume_header(c.input, read_options(c.options));
    return MemoryEstimate{io::estimate_read_peak_bytes(*c.header),
                          static_cast<std::uint64_t>(c.header->geometry.voxel_count()) * sizeof(std::int16_t)};
  };
  s.run = [](StageContext& c) {
    io::ReadResult r = io::read_volume(c.input, read_options(c.options), c.progress);
    c.metrics["format"] = io::to_string(r.header.format);
    c.metrics["stored_type"] = r.header.scalar_type;
    c.metrics["files"] = r.header.files.size();
    c.metrics["file_bytes"] = r.header.file_bytes;
    c.metrics["description"] = r.header.description;
    c.metrics["rescale"] = {{"slope", r.header.rescale_slope}, {"intercept_hu", r.header.rescale_intercept}};
    c.metrics["geometry"] = geometry_json(r.volume.geometry);
    c.metrics["frame"] = "LPS";
    for (auto& w : r.warnings) c.warnings.push_back(w);
    c.artifacts.put("volume", std::move(r.volume));
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
