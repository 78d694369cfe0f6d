// A binary mask from an HU band: the first step of the skin mask (everything denser than the air/tissue
// threshold) and of the bone mask (everything denser than the tissue/bone threshold), thesis ch. 4.
#pragma once

#include <optional>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

// Voxels with low_hu <= HU (and HU < high_hu when given) -> 1, every other voxel -> 0; the result has the
// volume's geometry. Thresholds are in HU and may be fractional (a suggestion midway between two peaks).
// Throws ConfigError for a non-finite threshold or high_hu <= low_hu, and InvalidInputError when the band
// selects no voxel or every voxel, naming the threshold, the count and the volume's HU range — a mask of
// nothing or of everything is always a wrong threshold (or the wrong file), never a usable segmentation.
LabelMap threshold_mask(const Volume& volume, double low_hu, std::optional<double> high_hu = {},
                        const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
