// The mask computation of the `skin_mask` and `bone_mask` stages as one function, so that a stage that
// reads a second scan (the rig stage's second pose) makes its bone mask exactly as bone_mask does.
#pragma once

#include <optional>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"
#include "volume/bone_cavity_fill.h"

namespace ivorybill::pipeline::stages {

struct MaskSettings {
  double threshold_hu = 0.0;                 // voxels at or above are in the mask (the thresholds artifact's value)
  bool fill_holes = false;                   // fill cavities not connected to the outside
  double min_island_mm3 = 5.0;               // drop connected pieces smaller than this
  double open_radius_mm = 0.0;               // morphological opening radius (0: none)
  double close_radius_mm = 0.0;              // morphological closing radius (0: none)
  std::optional<double> thin_cortex_low_hu;  // bone only: hysteresis low threshold (below threshold_hu)
  bool thin_cortex_halo_any_core = false;    // the halo beside any core, not core sheets (volume::CoreHalo)
  // Bone only: each bone's cavities filled (volume/bone_cavity_fill.h), values kBoneMaterial (thresholded),
  // kBoneWall (a pneumatic cavity's wall) and kBoneInterior; false leaves the cortical shells as thresholded.
  // The bone_mask stage's option `solid` (default true) sets it.
  bool solid = false;
  double solid_max_gap_mm = volume::BoneCavityFillOptions{}.max_gap_mm;
  double solid_min_enclosure = volume::BoneCavityFillOptions{}.min_enclosure;
  const char* artifact = "bone_mask";  // named in errors ("bone_mask.thin_cortex_low_hu ...")
};

// Threshold (or thin-cortex hysteresis), metal region re-decided (metal_mask non-null), close, open,
// fill holes, islands dropped, cropped to the nonzero box grown by 2 voxels, cavities filled (solid). Writes the
// bone_mask stage's metrics into `metrics`. ConfigError when thin_cortex_low_hu is not below the threshold,
// InvalidInputError when nothing is left.
LabelMap compute_mask(const Volume& hu, const MaskSettings& settings, const LabelMap* metal_mask,
                      nlohmann::json& metrics, const ProgressCallback& progress = {});

}  // namespace ivorybill::pipeline::stages
