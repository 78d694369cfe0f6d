// The exact Euclidean distance transform of a mask in mm (Felzenszwalb & Huttenlocher 2012, "Distance
// transforms of sampled functions", Theory of Computing 8: separable, linear time): per voxel, the distance
// from its centre to the nearest site's centre, honouring anisotropic spacing. Sites are the nonzero
// (foreground) or the zero (background) voxels of a box of the grid; beyond the box there are either no sites
// (a mask touching the box's face is not eroded from it) or only sites (the volume's border counts as
// background: a bone cut by the scan's edge ends there). Parallel over lines (TBB).
#pragma once

#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "volume/crop.h"

namespace ivorybill::volume {

enum class DistanceSites {
  foreground,  // distance to the nearest nonzero voxel
  background,  // distance to the nearest zero voxel
};

enum class BeyondBox {
  no_sites,  // voxels outside the box are neither sites nor obstacles: ignored
  sites,     // the voxel layer just outside the box is all sites
};

// Squared distance (mm²) from every voxel of `box` to the nearest site, box-local layout (i fastest);
// +inf where the box holds no site and beyond == no_sites.
std::vector<float> squared_distance_mm2(const LabelMap& mask, DistanceSites sites, const IndexBox& box,
                                        BeyondBox beyond, const ProgressCallback& progress = {});

// Distance (mm) from each voxel centre of the whole grid to the nearest zero voxel's centre, 0 on zero
// voxels; outside the volume counts as zero (BeyondBox::sites), so no distance exceeds the way out.
std::vector<float> distance_to_background_mm(const LabelMap& mask, const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
