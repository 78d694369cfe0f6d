// How well a mask agrees with a reference on the same grid: the measures feather removal and the phantom's tests
// score masks by.
#pragma once

#include <cstdint>

#include "core/image.h"

namespace ivorybill::volume {

// Dice coefficient of the nonzero voxels of a and b, 2|a ∩ b| / (|a| + |b|); 0 when both are empty. Same grid.
double dice_coefficient(const LabelMap& a, const LabelMap& b);

// The share of the voxels `labels` gives `label` that are nonzero in `mask`; 0 when no voxel has the label.
double fraction_of_label_in(const LabelMap& mask, const LabelMap& labels, std::uint8_t label);

}  // namespace ivorybill::volume
