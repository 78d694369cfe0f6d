// A bone mask made solid: each bone's cavity (pneumatic air, marrow, the braincase's brain) filled, so that the
// mask is the bones' envelope (cortex and cavity) rather than their cortical shells. A plain 3D hole fill
// (fill_holes.h) fails on real scans: where a cortex is thinner than the scanner's blur it falls below the
// threshold in patches, and one such perforation connects the cavity to the outside.
//
// Method, per 26-connected piece of the mask (a cavity belongs to the piece that walls it; a space enclosed
// only by several pieces — between touching bones — is not a cavity):
//  1. Background the piece encloses completely is filled (as fill_holes).
//  2. For each ball radius r of a series (one voxel up to max_gap_mm / 2): the background a ball of radius r
//     reaches from outside the piece without touching it is the piece's exterior at scale r (an opening of
//     the background, grown only from the outside). What is left consists of narrow crevices of the outer
//     surface, which no ball fits into, and of cavities, where a ball fits but cannot get out because every
//     perforation is narrower than 2 r. A leftover region holding a ball centre is a cavity candidate; it is
//     filled when bone walls at least min_enclosure of its boundary (faces to the piece against faces to
//     the exterior), so a region merely cupped by a bone stays outside. Crevices stay outside: the outer
//     surface does not move.
// The union over radii is the fill: small radii keep narrow cavities (a radius wider than a cavity finds no
// ball centre in it), large ones bridge wide perforations. What it cannot tell from a cavity: a region
// walled by one piece whose gaps are narrower than max_gap_mm everywhere (a rib cage in one piece with ribs
// closer than that) — keep max_gap_mm below the spacing of such bars.
// Distances are exact Euclidean distances in mm (distance_transform.h), so anisotropic spacing is honoured.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

// Values of a solid bone mask.
inline constexpr std::uint8_t kBoneMaterial = 1;  // the mask as thresholded: cortex, solid bone
inline constexpr std::uint8_t kBoneInterior = 2;  // filled: cavity, marrow, a perforation's plug
// Material below the threshold, found as the wall of a pneumatic cavity (the bone_mask stage): counted as
// material, but not part of the thresholded mask (value kBoneMaterial alone gives that back).
inline constexpr std::uint8_t kBoneWall = 3;

struct BoneCavityFillOptions {
  // The widest perforation of a cortical shell that is bridged, mm. Balls of radius up to half of it are
  // tried; a cavity narrower than a ball is still found by the smaller ones.
  double max_gap_mm = 4.0;
  // Fraction of a cavity candidate's boundary faces that must touch its bone (against faces open to the
  // exterior): 1 for a closed shell, less for a perforated one; a notch or a cup of the outer surface
  // scores low.
  double min_enclosure = 0.6;
  std::string validate() const;  // "" or what is wrong
};

struct BoneCavityFill {
  LabelMap solid;                    // the input's values where it was nonzero, kBoneInterior where filled, 0 elsewhere
  std::int64_t material_voxels = 0;  // nonzero input voxels
  std::int64_t enclosed_voxels = 0;  // filled by step 1 (completely enclosed)
  std::int64_t perforated_voxels = 0;  // filled by step 2 only (cavities open through perforations)
  std::vector<double> radii_mm;        // the ball radii tried
  int pieces = 0;
  int cavities_accepted = 0;  // candidates filled (over all radii; one cavity may count at several radii)
  int cavities_rejected = 0;  // candidates below min_enclosure
  nlohmann::json to_json(double voxel_mm3) const;
};

// `material`: nonzero = bone (kBoneMaterial, or kBoneInterior for interior already known; values are kept).
// ConfigError for invalid options; InvalidInputError for a mask without voxels.
BoneCavityFill fill_bone_cavities(const LabelMap& material, const BoneCavityFillOptions& options = {},
                                  const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
