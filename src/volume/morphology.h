// Binary morphological opening and closing of a mask (thesis ch. 4: smoothing away thin bridges between
// bones and closing pinholes in the skin before the surface is extracted).
//
// The structuring element is the ball of radius_mm in physical space: an ellipsoid in voxel index space for
// anisotropic spacing (0.26 × 0.26 × 0.518 mm for the tucked scan, thesis ch. 4; docs/references.md). Erosion and
// dilation are thresholds of an exact Euclidean distance transform in mm (Felzenszwalb & Huttenlocher 2012,
// "Distance transforms of sampled functions", Theory of Computing 8: separable, linear time), so the cost does
// not grow with the radius, unlike a brute-force ball; it is computed only inside the mask's bounding box
// grown by the radius. Outside the volume counts as neither foreground nor background (no sites), so a mask
// touching the volume's border is not eroded from the border.
#pragma once

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

// Voxels whose centre lies within radius_mm of a nonzero voxel -> 1 (Minkowski sum with the ball).
LabelMap dilate_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress = {});
// Nonzero voxels farther than radius_mm from every zero voxel of the volume -> 1.
LabelMap erode_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress = {});
// Erosion then dilation: removes parts thinner than about 2 × radius_mm (bridges, specks), keeps the rest.
// radius_mm = 0 returns a 0/1 copy. Throws ConfigError for a negative or non-finite radius.
LabelMap open_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress = {});
// Dilation then erosion: fills gaps and pits narrower than about 2 × radius_mm, keeps the rest.
LabelMap close_mask(const LabelMap& mask, double radius_mm, const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
