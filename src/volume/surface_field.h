// The HU field a skin or bone isosurface is extracted from (thesis ch. 4). Contouring the binary mask would
// put the surface on voxel faces (staircases of 0.26–0.52 mm); contouring the CT's own blurred HU at the
// threshold keeps sub-voxel accuracy (the half-maximum argument in threshold_suggestion.h). This field is
// the HU volume edited only where the mask overruled the threshold, so the isosurface at threshold_hu
// follows the mask's decisions (holes filled, islands dropped, open/close) and the HU everywhere else.
//
// Per voxel, with t = threshold_hu:
//   in the mask, HU <  t (the mask added it: a filled cavity, a closed gap) -> max(HU, inside_hu)
//   not in the mask, HU >= t (the mask removed it: a dropped island, an opened bridge) -> min(HU, outside_hu)
//   otherwise (mask and threshold agree) -> HU unchanged.
// Where mask and threshold agree on both ends of a voxel edge, both values are unchanged, so the linearly
// interpolated crossing of t on that edge — the sub-voxel surface position — is exactly where it was.
// Surface only moves on edges touching an overruled voxel, which is where the mask asks for a change.
//
// Choice of inside/outside: t ± a margin, e.g. inside_hu = t + m, outside_hu = t − m with m about a quarter
// of the peak separation (≈ 250 HU for air/tissue, ≈ 120 HU for tissue/bone). Any m > 0 makes an overruled
// voxel fall on the side the mask wants, also after a later convex smoothing (Gaussian blur), because its
// neighbours that agree with the mask are already on that side. A moderate m (instead of the tissue or air
// peak value) places a new crossing between an overruled voxel and an agreeing neighbour near the middle of
// the edge rather than pushing it onto the neighbour, and keeps any blur from spreading a large artificial
// step into agreeing voxels nearby.
#pragma once

#include "core/image.h"

namespace ivorybill::volume {

// hu and final_mask must share the grid. Requires outside_hu < threshold_hu < inside_hu (ConfigError
// otherwise); InvalidInputError when the grids differ. Values are clamped to the int16 HU range.
// The same edit in place on `field` (for example a cropped copy of the HU volume): one copy fewer.
void edit_surface_field(Volume& field, const LabelMap& final_mask, double threshold_hu, double inside_hu,
                        double outside_hu);

Volume surface_field(const Volume& hu, const LabelMap& final_mask, double threshold_hu, double inside_hu,
                     double outside_hu);

}  // namespace ivorybill::volume
