// Pneumatic bone cavities filled into a bone mask: a pneumatized bone (a bird's humerus) is a thin cortical
// shell around air. At 1 mm voxels its 0.5-0.6 mm wall averages with the air inside and the flesh outside
// and peaks at 150-300 HU, so even the thin-cortex (hysteresis) mask keeps only scattered voxels of it
// (sample phantom: 157 of the humerus's 1243 voxels) and the bone falls apart into specks that neither
// bone separation nor a joint fit can use. The air inside, though, is unmistakable (-1000 HU) and enclosed:
// interior air bounded by a wall brighter than flesh is a bone cavity, and cavity + wall is the bone.
//
// Method (deterministic): 6-connected components of voxels below air_hu that do not touch the volume's
// border (the outside air does; a cavity is enclosed); a component is a bone cavity when its wall (the voxels
// 26-adjacent to it) is brighter than flesh — median HU above wall_hu — and holds at least one bone-mask voxel
// within wall_search_voxels; such a cavity and its wall are added to the mask. Lungs and air sacs are
// interior air too, but their walls are flesh (median near +60 HU) and they are rejected.
// Units: HU; the mask keeps the volume's geometry.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"

namespace ivorybill::rig {

struct PneumaticCavityOptions {
  double air_hu = -400.0;  // cavity voxels: well below flesh (+60) and above air's noise (-1000 +- 20)
  // A cavity's wall median above this is bone: flesh is +40...+80 HU (thesis ch. 4; docs/references.md); a 0.6 mm
  // cortex averaged over a 1 mm voxel with air and flesh peaks at 150-300 HU.
  double wall_hu = 120.0;
  double min_cavity_mm3 = 2.0;     // smaller interior air (noise, a partial-volume speck) is ignored
  double max_cavity_mm3 = 5000.0;  // larger interior air is an air sac or lung, not a bone cavity
  int wall_search_voxels = 2;      // a bone-mask voxel within this many voxels of the cavity ties it to bone
  // The wall added: the cavity's 26-neighbours, and beyond them out to this many voxels the ones brighter than
  // wall_hu. A cortex straddles voxels, its blur reaching up to three from the cavity at 1 mm voxels (sample
  // phantom, docs/rig.md); without them the bone's outer layer stays a ragged patchwork.
  int wall_voxels = 3;
  std::string validate() const;  // "" or what is wrong
};

struct PneumaticCavityResult {
  LabelMap mask;  // the bone mask with the cavities and their walls set to 1
  int interior_air_components = 0;
  int cavities_filled = 0;
  int rejected_flesh_wall = 0;  // interior air with a flesh-like wall (lung, air sac) or no bone near
  std::int64_t added_voxels = 0;
  double added_mm3 = 0.0;
  nlohmann::json to_json() const;
};

// `hu` and `bone_mask` share one geometry (InvalidInputError otherwise); ConfigError for invalid options.
PneumaticCavityResult fill_pneumatic_cavities(const Volume& hu, const LabelMap& bone_mask,
                                              const PneumaticCavityOptions& options = {});

}  // namespace ivorybill::rig
