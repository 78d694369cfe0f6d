// Stages `skin_mask` and `bone_mask`: threshold, optional hole filling, islands below a size dropped
// (every other piece kept: a bird skeleton in CT is many pieces), optional open/close with a radius in mm.
// When a `metal` stage ran before, its region is re-decided from the slices around the metal first.
#include <map>

#include <fmt/format.h>

#include "core/atomic_file.h"

#include "phantom/phantom.h"
#include "pipeline/stages/masks.h"
#include "pipeline/stages/stages.h"
#include "rig/pneumatic_cavities.h"
#include "volume/bone_pieces.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/fill_holes.h"
#include "volume/metal.h"
#include "volume/morphology.h"
#include "volume/thin_cortex_bone_mask.h"
#include "volume/threshold_mask.h"

namespace ivorybill::pipeline::stages {

namespace {

// Pneumatized bones first (rig/pneumatic_cavities.h): their cortex against air is the faintest bone of a scan
// (bone averaged with -1000 HU air falls below the threshold first), so the threshold keeps little of a
// pneumatic shell; the air it walls is unmistakable. The cavity (below the cavity's air level) becomes interior,
// its wall (the cavity's 26-neighbours: the cortex's inner half, inside the envelope) material (kBoneWall). The wider
// wall the rig takes (voxels brighter than the wall level up to three out) would grow the outer surface.
nlohmann::json with_pneumatic_cavities(const Volume& hu, LabelMap& mask) {
  rig::PneumaticCavityOptions o;
  o.wall_voxels = 1;
  rig::PneumaticCavityResult r = rig::fill_pneumatic_cavities(hu, mask, o);
  for (std::size_t v = 0; v < mask.voxels.size(); ++v)
    if (!mask.voxels[v] && r.mask.voxels[v])
      mask.voxels[v] = hu.voxels[v] < o.air_hu ? volume::kBoneInterior : volume::kBoneWall;
  return r.to_json();
}

}  // namespace

LabelMap compute_mask(const Volume& hu, const MaskSettings& settings, const LabelMap* metal_mask,
                      nlohmann::json& metrics, const ProgressCallback& progress) {
  const double threshold = settings.threshold_hu;
  const std::string artifact = settings.artifact;
  LabelMap mask;
  if (settings.thin_cortex_low_hu) {
    volume::ThinCortexOptions tc;
    tc.core_hu = threshold;
    tc.low_hu = *settings.thin_cortex_low_hu;
    tc.halo = settings.thin_cortex_halo_any_core ? volume::CoreHalo::any_core : volume::CoreHalo::core_sheets;
    if (tc.low_hu >= threshold)
      throw ConfigError(fmt::format("{}.thin_cortex_low_hu ({} HU) must lie below the bone threshold ({} HU)", artifact,
                                    tc.low_hu, threshold));
    volume::ThinCortexMask thin = volume::thin_cortex_bone_mask(hu, tc, progress);
    metrics["thin_cortex"] = {
        {"low_hu", tc.low_hu}, {"added_voxels", thin.added_voxels}, {"halo_voxels", thin.halo_voxels}};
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
  // What follows works on the thresholded voxels' bounding box: a specimen fills a fraction of the field (a quarter of
  // the thesis-size phantom's). Its margin is the final crop's (below), two voxels; one would do for hole filling: the
  // background outside the box is one piece that reaches the volume's border and touches the margin all round, so
  // the holes are those of the whole volume. Opening and closing reach farther, so with them the whole mask is kept.
  if (settings.close_radius_mm == 0 && settings.open_radius_mm == 0)
    if (const auto box = volume::nonzero_bounds(mask, 2)) mask = volume::crop(mask, *box);
  metrics["threshold_hu"] = threshold;
  metrics["thresholded_mm3"] = static_cast<double>(count(mask)) * voxel_mm3;
  if (settings.close_radius_mm > 0) mask = volume::close_mask(mask, settings.close_radius_mm, progress);
  if (settings.open_radius_mm > 0) mask = volume::open_mask(mask, settings.open_radius_mm, progress);
  if (settings.fill_holes)
    metrics["holes_filled_mm3"] = static_cast<double>(volume::fill_holes(mask, progress)) * voxel_mm3;
  volume::IslandRemoval islands = volume::remove_small_components(mask, settings.min_island_mm3, progress);
  // The pieces' boxes in the volume's voxels, as a user finds them in the scan.
  const volume::IndexBox at = volume::box_in(hu.geometry, mask.geometry);
  for (volume::ComponentStats& c : islands.components)
    for (int a = 0; a < 3; ++a) c.bbox_min[a] += at.lo[a], c.bbox_max[a] += at.lo[a];
  metrics["islands"] = islands.to_json();
  const std::int64_t kept = count(mask);
  if (kept == 0)
    throw InvalidInputError(fmt::format("{}: nothing is left after dropping islands below {} mm3 (threshold {} HU)",
                                        artifact, settings.min_island_mm3, threshold));
  metrics["mask_mm3"] = static_cast<double>(kept) * voxel_mm3;
  // Kept over the specimen's bounding box only; two voxels of margin hold the blurred edge that the
  // isosurface interpolates.
  LabelMap cropped = volume::crop(mask, *volume::nonzero_bounds(mask, 2));
  std::vector<std::uint8_t>().swap(mask.voxels);
  const volume::IndexBox box = volume::box_in(hu.geometry, cropped.geometry);  // in the volume's voxels
  // Its origin from the volume's own, as one crop of it gives (two crops in a row round differently in the last
  // bits, and the volume cropped to `box` must lie on the mask's grid exactly).
  cropped.geometry.origin = hu.geometry.index_to_physical(glm::dvec3(box.lo[0], box.lo[1], box.lo[2]));
  metrics["bounding_box_voxels"] = {{"first", box.lo}, {"end", box.hi}};
  if (!settings.solid) return cropped;
  // The cavities are filled after cropping: each bone is filled on a grid of its own around it, and no cavity
  // reaches beyond the bone's box.
  volume::BoneCavityFillOptions fill;
  fill.max_gap_mm = settings.solid_max_gap_mm;
  fill.min_enclosure = settings.solid_min_enclosure;
  if (const std::string e = fill.validate(); !e.empty()) throw ConfigError(fmt::format("{}.solid_{}", artifact, e));
  for (std::uint8_t& v : cropped.voxels) v = v ? volume::kBoneMaterial : 0;
  nlohmann::json pneumatic = with_pneumatic_cavities(volume::crop(hu, box), cropped);
  volume::BoneCavityFill solid = volume::fill_bone_cavities(cropped, fill, progress);
  metrics["solid"] = solid.to_json(voxel_mm3);
  metrics["solid"]["pneumatic_cavities"] = pneumatic;
  std::int64_t material = 0, interior = 0;
  for (const std::uint8_t v : solid.solid.voxels) {
    material += v == volume::kBoneMaterial || v == volume::kBoneWall;
    interior += v == volume::kBoneInterior;
  }
  metrics["material_mm3"] = static_cast<double>(material) * voxel_mm3;
  metrics["cavity_mm3"] = static_cast<double>(interior) * voxel_mm3;
  metrics["mask_mm3"] = static_cast<double>(material + interior) * voxel_mm3;
  return std::move(solid.solid);
}

namespace {

// The true bones a piece holds: its sample points classified by the truth (the label rule that rendered the
// phantom's `bones` map), the bones holding at least a tenth of them, most first.
nlohmann::json true_bones_of(const volume::BonePiece& piece, const phantom::SpecimenTruth& truth) {
  std::map<int, int> count;
  int classified = 0;
  for (const glm::dvec3& p : piece.sample_mm)
    if (const int id = truth.classify(p).bone_id; id != 0) ++count[id], ++classified;
  std::vector<std::pair<int, int>> order(count.begin(), count.end());
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  nlohmann::json bones = nlohmann::json::array();
  for (const auto& [id, n] : order)
    if (10 * n >= classified)
      bones.push_back({{"name", truth.bone(id).name}, {"share", static_cast<double>(n) / classified}});
  return bones;
}

// Per piece of the bone mask: envelope, material and cavity (air and soft tissue by the HU), box and centroid;
// with a truth, the bones it holds. Totals of the cavity's air and soft tissue go into `metrics`.
nlohmann::json bone_piece_table(const Volume& hu, const LabelMap& mask, double air_tissue_hu,
                                const std::filesystem::path& truth_file, nlohmann::json& metrics) {
  const Volume part = volume::crop(hu, volume::box_in(hu.geometry, mask.geometry));
  const std::vector<volume::BonePiece> pieces = volume::measure_bone_pieces(mask, part, air_tissue_hu);
  std::optional<phantom::SpecimenTruth> truth;
  if (!truth_file.empty()) truth = phantom::SpecimenTruth::from_json(nlohmann::json::parse(read_file(truth_file)));
  // Boxes in the volume's voxel index, as the islands list gives them.
  const volume::IndexBox offset = volume::box_in(hu.geometry, mask.geometry);
  nlohmann::json table = nlohmann::json::array();
  double air = 0.0, soft = 0.0;
  for (const volume::BonePiece& p : pieces) {
    nlohmann::json row = p.to_json();
    for (int a = 0; a < 3; ++a) {
      row["bbox_min_ijk"][a] = p.bbox_min[a] + offset.lo[a];
      row["bbox_max_ijk"][a] = p.bbox_max[a] + offset.lo[a];
    }
    if (truth) {
      row["true_bones"] = true_bones_of(p, *truth);
      row["name"] = row["true_bones"].empty() ? nlohmann::json(nullptr) : row["true_bones"][0]["name"];
    }
    air += p.cavity_air_mm3;
    soft += p.cavity_soft_tissue_mm3;
    table.push_back(std::move(row));
  }
  metrics["cavity_air_mm3"] = air;
  metrics["cavity_soft_tissue_mm3"] = soft;
  return table;
}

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
  // 2: thin_cortex_halo (core_sheets by default)
  s.version = 2;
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
  if (std::string(kind.name) == "bone_mask") {
    s.options.push_back(optional_number_option(
        "thin_cortex_low_hu", -1024, 3071, "HU",
        "keep fainter bone connected to bone above the threshold (hysteresis, volume/thin_cortex_bone_mask.h): "
        "sub-voxel cortical shells; empty: the threshold alone"));
    s.options.push_back(choice_option(
        "thin_cortex_halo", "core_sheets", {"core_sheets", "any_core"},
        "which faint voxels are the blurred edge and dropped: those beside bone above the threshold in sheets "
        "(core_sheets: a cortex thinner than a voxel that reaches the threshold only in spots keeps its faint "
        "wall) or beside any voxel above it (any_core: the earlier rule, which breaks such shafts into "
        "fragments; docs/surfaces.md)"));
    const volume::BoneCavityFillOptions fill;
    s.options.push_back(boolean_option(
        "solid", true,
        "the bones as solids: each bone's cavities (air, marrow) filled, also through perforations of a thin "
        "cortex (volume/bone_cavity_fill.h); false: the cortical shells as thresholded"));
    s.options.push_back(number_option("solid_max_gap_mm", fill.max_gap_mm, 0, 100, "mm",
                                      "solid: the widest perforation of a cortical shell that is bridged (balls up "
                                      "to half of it are tried); keep it below the gaps between the bars of a cage"));
    s.options.push_back(number_option("solid_min_enclosure", fill.min_enclosure, 0, 1, "",
                                      "solid: the fraction of a cavity's boundary its bone must wall (the rest is "
                                      "perforations); lower fills more of a cup-shaped bone's hollow"));
  }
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
    if (!is_skin) m.thin_cortex_halo_any_core = c.options.text("thin_cortex_halo") == "any_core";
    m.solid = !is_skin && c.options.boolean("solid");
    if (m.solid) {
      m.solid_max_gap_mm = c.options.number("solid_max_gap_mm");
      m.solid_min_enclosure = c.options.number("solid_min_enclosure");
    }
    m.artifact = is_skin ? "skin_mask" : "bone_mask";
    const LabelMap* metal = c.artifacts.has("metal_mask") ? &c.artifacts.get<LabelMap>("metal_mask") : nullptr;
    LabelMap mask = compute_mask(hu, m, metal, c.metrics, c.progress);
    if (!is_skin) c.metrics["pieces"] = bone_piece_table(hu, mask, t.air_tissue_hu, c.truth, c.metrics);
    c.artifacts.put(artifact, std::move(mask));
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
