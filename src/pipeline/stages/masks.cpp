// Stages `skin_mask` and `bone_mask`: threshold, optional hole filling, islands below a size dropped
// (every other piece kept: a bird skeleton in CT is many pieces), optional open/close with a radius in mm.
// When a `metal` stage ran before, its region is re-decided from the slices around the metal first.
#include <fmt/format.h>

#include "pipeline/stages/masks.h"
#include "pipeline/stages/stages.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/fill_holes.h"
#include "volume/metal.h"
#include "volume/morphology.h"
#include "volume/thin_cortex_bone_mask.h"
#include "volume/threshold_mask.h"

namespace ivorybill::pipeline::stages {

LabelMap compute_mask(const Volume& hu, const MaskSettings& settings, const LabelMap* metal_mask,
                      nlohmann::json& metrics, const ProgressCallback& progress) {
  const double threshold = settings.threshold_hu;
  const std::string artifact = settings.artifact;
  LabelMap mask;
  if (settings.thin_cortex_low_hu) {
    volume::ThinCortexOptions tc;
    tc.core_hu = threshold;
    tc.low_hu = *settings.thin_cortex_low_hu;
    if (tc.low_hu >= threshold)
      throw ConfigError(fmt::format("{}.thin_cortex_low_hu ({} HU) must lie below the bone threshold ({} HU)", artifact,
                                    tc.low_hu, threshold));
    volume::ThinCortexMask thin = volume::thin_cortex_bone_mask(hu, tc, progress);
    metrics["thin_cortex"] = {{"low_hu", tc.low_hu}, {"added_voxels", thin.added_voxels}, {"halo_voxels", thin.halo_voxels}};
    mask = std::move(thin.mask);
  } else {
    mask = volume::threshold_mask(hu, threshold, std::nullopt, progress);
  }
  const double voxel_mm3 = hu.geometry.voxel_volume_mm3();
  // Embedded metal (stage `metal`): inside its halo and streaks the threshold is not trusted; those
  // voxels take the HU interpolated across the metal's slices, so the pellet stays out of the bone mask
  // and its streaks neither punch holes in nor add specks to the skin.
  if (metal_mask) {
    const std::int64_t changed = volume::rethreshold_across_region(mask, hu, threshold, *metal_mask);
    metrics["metal_region_changed_voxels"] = changed;
  }
  auto count = [](const LabelMap& m) {
    std::int64_t n = 0;
    for (auto v : m.voxels) n += v != 0;
    return n;
  };
  metrics["threshold_hu"] = threshold;
  metrics["thresholded_mm3"] = static_cast<double>(count(mask)) * voxel_mm3;
  if (settings.close_radius_mm > 0) mask = volume::close_mask(mask, settings.close_radius_mm, progress);
  if (settings.open_radius_mm > 0) mask = volume::open_mask(mask, settings.open_radius_mm, progress);
  if (settings.fill_holes) metrics["holes_filled_mm3"] = static_cast<double>(volume::fill_holes(mask, progress)) * voxel_mm3;
  volume::IslandRemoval islands = volume::remove_small_components(mask, settings.min_island_mm3, progress);
  metrics["islands"] = islands.to_json();
  const std::int64_t kept = count(mask);
  if (kept == 0)
    throw InvalidInputError(fmt::format("{}: nothing is left after dropping islands below {} mm3 (threshold {} HU)",
                                        artifact, settings.min_island_mm3, threshold));
  metrics["mask_mm3"] = static_cast<double>(kept) * voxel_mm3;
  // Kept over the specimen's bounding box only; two voxels of margin hold the blurred edge that the
  // isosurface interpolates.
  const volume::IndexBox box = *volume::nonzero_bounds(mask, 2);
  metrics["bounding_box_voxels"] = {{"first", box.lo}, {"end", box.hi}};
  return volume::crop(mask, box);
}

namespace {

struct MaskKind {
  const char* name;
  const char* artifact;
  bool fill_holes_default;
  double min_island_default_mm3;
  const char* summary;
};

StageDefinition mask_stage(const MaskKind& kind) {
  StageDefinition s;
  s.name = kind.name;
  s.summary = kind.summary;
  s.consumes = {"volume", "thresholds"};
  s.optional_consumes = {"metal_mask"};  // the metal stage's halo and streaks are re-decided when it ran
  s.produces = {kind.artifact};
  s.options = {
      boolean_option("fill_holes", kind.fill_holes_default, "fill cavities not connected to the outside"),
      number_option("min_island_mm3", kind.min_island_default_mm3, 0, 1e9, "mm3",
                    "drop connected pieces smaller than this; keep all others"),
      number_option("open_radius_mm", 0, 0, 50, "mm", "morphological opening radius (0: none); removes thin spurs"),
      number_option("close_radius_mm", 0, 0, 50, "mm", "morphological closing radius (0: none); bridges thin gaps"),
  };
  if (std::string(kind.name) == "bone_mask")
    s.options.push_back(optional_number_option(
        "thin_cortex_low_hu", -1024, 3071, "HU",
        "keep fainter bone connected to bone above the threshold (hysteresis, volume/thin_cortex_bone_mask.h): "
        "sub-voxel cortical shells; empty: the threshold alone"));
  // Working: the full-size mask (1 byte per voxel) and its cropped copy; hole filling and labelling work
  // on row runs, which are few. Kept: the mask over the specimen's box, about half the field or less
  // (a quarter of it on the thesis-size phantom; measured peak of the whole pipeline there: 2.0 GB).
  s.estimate = [](EstimateContext& c) {
    std::uint64_t voxels = c.header ? static_cast<std::uint64_t>(c.header->geometry.voxel_count()) : 0;
    return MemoryEstimate{voxels * 2 + (64ull << 20), voxels / 2};
  };
  const std::string artifact = kind.artifact;
  const bool is_skin = std::string(kind.name) == "skin_mask";
  s.run = [artifact, is_skin](StageContext& c) {
    const Volume& hu = c.artifacts.get<Volume>("volume");
    const auto& t = c.artifacts.get<Thresholds>("thresholds");
    MaskSettings m;
    m.threshold_hu = is_skin ? t.air_tissue_hu : t.tissue_bone_hu;
    m.fill_holes = c.options.boolean("fill_holes");
    m.min_island_mm3 = c.options.number("min_island_mm3");
    m.open_radius_mm = c.options.number("open_radius_mm");
    m.close_radius_mm = c.options.number("close_radius_mm");
    if (!is_skin && c.options.has("thin_cortex_low_hu")) m.thin_cortex_low_hu = c.options.number("thin_cortex_low_hu");
    m.artifact = is_skin ? "skin_mask" : "bone_mask";
    const LabelMap* metal = c.artifacts.has("metal_mask") ? &c.artifacts.get<LabelMap>("metal_mask") : nullptr;
    c.artifacts.put(artifact, compute_mask(hu, m, metal, c.metrics, c.progress));
  };
  return s;
}

}  // namespace

StageDefinition skin_mask_stage() {
  // Skin: specks of noise outside the body are far below 50 mm3 (a few voxels); the smallest real part
  // (a toe tip) is larger.
  return mask_stage({"skin_mask", "skin_mask", true, 50.0,
                     "everything denser than the air/tissue threshold, cavities filled, specks dropped"});
}

StageDefinition bone_mask_stage() {
  // Bone: keep every bone; the smallest of the phantom's (an alular digit) encloses ~15 mm3.
  return mask_stage({"bone_mask", "bone_mask", false, 5.0,
                     "everything denser than the tissue/bone threshold, specks dropped, every bone kept"});
}

}  // namespace ivorybill::pipeline::stages
