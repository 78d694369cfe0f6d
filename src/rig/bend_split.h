// Bones that touch at a joint without a visible gap, split where their centreline turns.
//
// A limb's bones meet at angles: the humerus and forearm at the elbow, the forearm and hand at the wrist, the
// femur, tibiotarsus and tarsometatarsus at knee and ankle. When the scan shows no joint space (the joint is
// tight, the voxels coarse, the bones overlap in the fold), the bone mask holds the chain as one piece, with no
// constriction for the watershed to cut. Its centreline still turns at every joint, and a bone's shaft does not.
//
// Method, per piece: the geodesic distance inside the piece from one end (the far end of a double sweep) orders
// its voxels along the chain; the centroids of slabs of equal geodesic distance trace the centreline; the turn at
// each point is the angle between the centreline's directions over a window before and after it (a few radii of
// the piece long, so a voxel step or a condyle is no turn). At the sharpest turn above min_turn_deg, with an arm of
// at least min_arm_radii radii on both sides, the piece is cut across at that geodesic distance, and each part is
// searched again (a wing has two such joints). The radius is the piece's 90th percentile of the distance to the
// background (the half-width of its thicker shafts).
//
// What it cannot do: split bones that meet end to end in a straight line (no turn; the watershed's constriction
// and the thickness jump of bone_separation.h are for those), or bones folded flat against each other along their
// whole length (the geodesic then crosses between them).
#pragma once

#include <cstddef>
#include <vector>

#include "core/image.h"

namespace ivorybill::rig {

struct BendSplitOptions {
  double min_turn_deg = 40.0;  // a turn of the centreline sharper than this is a joint
  double window_radii = 3.0;   // the centreline's direction is taken over this many radii before and after
  double min_arm_radii = 4.0;  // both parts at least this many radii long
  int max_cuts = 4;            // cuts per piece at most (a wing's elbow and wrist, a leg's knee and ankle)
  // Pieces (and parts) thinner than this many voxels are left alone: the centreline of a cortical shell's
  // fragment (a bone whose marrow or air the mask lost) is no bone's axis.
  double min_radius_voxels = 1.5;
};

struct BendCut {
  int piece = -1, new_piece = -1;  // the part before the cut becomes new_piece
  double turn_deg = 0.0;
  glm::dvec3 where{0.0};  // mm LPS: the centreline point of the cut
};

// Cuts piece `id` of `piece` (per voxel of `mask`'s grid; -1 outside every piece) at its bends. `voxels`: the
// piece's voxels; `dt`: distance to the background, mm; `next_id`: the id a new part takes (incremented).
// Returns the cuts made.
std::vector<BendCut> split_at_bends(const ImageGeometry& grid, const std::vector<float>& dt,
                                    const std::vector<std::size_t>& voxels, int id, std::vector<int>& piece,
                                    int& next_id, const BendSplitOptions& options = {});

}  // namespace ivorybill::rig
