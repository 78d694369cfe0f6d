// Filling the cavities of a mask (thesis ch. 4: the skin surface is the outside of the body, so air inside
// it — the pneumatic humerus, air sacs, the trachea's closed-off parts — must not make inner surfaces).
#pragma once

#include <cstdint>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

// Sets to 1 every 0-voxel that is not 6-connected (through 0-voxels sharing a face) to the border of the
// volume, and returns how many voxels it set. Face connectivity for the background pairs with the
// 26-connectivity used for components, so a diagonal crack in a wall does not let a cavity "leak" out.
// A cavity that opens to the outside through the border or a face-connected channel is left open.
// Throws InvalidInputError for a mask without voxels.
std::int64_t fill_holes(LabelMap& mask, const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
