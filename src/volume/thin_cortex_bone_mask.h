// A bone mask that keeps thin cortex: hysteresis thresholding (Canny's two-threshold idea applied to HU).
//
// Why: the half-maximum bone threshold (midway between soft tissue and cortical bone, ~530 HU) is right for
// bone thicker than the scanner's blur, but a cortical shell thinner than a voxel (a pneumatic wing bone's
// 0.5-0.6 mm wall in 1 x 1 x 1.7 mm voxels) never reaches it: its voxels average bone with marrow air or
// soft tissue and peak at a few hundred HU. A lower threshold alone would also admit noise and denser soft
// tissue; requiring the low-threshold voxels to be connected (26-connectivity) to voxels above the core
// threshold keeps only faint bone attached to unmistakable bone.
// Units: HU. The result has the volume's geometry (1 = bone).
#pragma once

#include <string>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

// Which core voxels' faint neighbours drop_faint_beside_core takes out.
enum class CoreHalo {
  // Core in sheets: a core voxel with at least five core voxels among its 26 neighbours, as on a wall that
  // reaches core_hu along its surface or inside thicker bone. A cortex thinner than a voxel at coarse voxels
  // reaches core_hu only in isolated spots and lines along a shaft; its faint voxels carry the rest of the wall,
  // they stay, and the shaft stays in one piece.
  core_sheets,
  // Every core voxel: what stays is the core and the faint voxels at least a voxel from it. It comes apart where
  // bones touch through faint voxels (a joint narrower than a voxel), so bone separation works on it; at coarse
  // voxels it also cuts a sub-voxel cortex into fragments around its core spots.
  any_core,
};

struct ThinCortexOptions {
  double core_hu = 530;  // unmistakable bone: the usual half-maximum bone threshold
  double low_hu = 250;   // faint bone: HU of a sub-voxel cortex, well above soft tissue (+60) and its noise
  // Faint voxels beside core are dropped when true (drop_faint_beside_core with `halo`): around bone whose wall
  // reaches core_hu they are the blurred edge, outside the half-maximum surface, and keeping them would grow every
  // bone by a voxel (and bridge nearby bones).
  bool drop_core_halo = true;
  CoreHalo halo = CoreHalo::core_sheets;
  std::string validate() const;  // "" or what is wrong (non-finite, low >= core)
};

struct ThinCortexMask {
  LabelMap mask;
  std::int64_t core_voxels = 0;   // voxels >= core_hu
  std::int64_t added_voxels = 0;  // voxels in [low_hu, core_hu) connected to the core (and kept)
  std::int64_t halo_voxels = 0;   // of those, dropped as the blurred edge of core bone
};

// Clears the voxels of `mask` (on hu's grid) below core_hu that have a `halo` core voxel among their 26
// neighbours; returns how many. Throws InvalidInputError when the mask is not on the volume's grid.
std::int64_t drop_faint_beside_core(const Volume& hu, double core_hu, CoreHalo halo, LabelMap& mask);

// Throws ConfigError for invalid options, InvalidInputError when no voxel reaches core_hu.
ThinCortexMask thin_cortex_bone_mask(const Volume& hu, const ThinCortexOptions& options,
                                     const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
