// The inscribed-ball radius of a mask (the "local thickness" of Hildebrand & Rüegsegger 1997, "A new method
// for the model-independent assessment of thickness in three-dimensional images", J. Microscopy 185, as a
// radius): per mask voxel, the radius of the largest ball that lies inside the mask and covers the voxel,
// centred anywhere. Unlike the distance to the background it does not fall toward a structure's surface, so
// it is a property of the structure: where a thin bone meets a thick one it jumps, along a tapering shaft it
// changes smoothly. A different quantity from volume/local_thickness.h, the partial-volume thickness of
// sheets thinner than a voxel (a line integral of the HU fill fraction).
// Units: mm; voxel index and linear index of the mask's grid.
#pragma once

#include <vector>

#include "core/image.h"

namespace ivorybill::volume {

// `distance_mm`: the mask's distance to the background per voxel (distance_to_background_mm). Each mask
// voxel is a ball centre of radius distance_mm[v]; a ball covers the voxels whose centres lie closer than
// radius + cover_margin_mm (the distance runs between voxel centres while the surface lies half a voxel
// farther out, so without a margin a ball leaves out outermost voxels the discrete surface's bumps put
// beyond its radius). Returns the radius per voxel in mm, 0 on the background and on voxels no ball covers
// (none once cover_margin_mm >= 0). Balls may paint across into a touching thinner structure by the margin.
std::vector<float> inscribed_ball_radius_mm(const LabelMap& mask, const std::vector<float>& distance_mm,
                                            double cover_margin_mm);

}  // namespace ivorybill::volume
