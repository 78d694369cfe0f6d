// Bone separation: the bone mask of a bird skeleton split into named bones (a label map, one label per
// bone) with their names in the phantom's / rig's vocabulary ("sternum", "l_humerus", "cervical_3", ...).
//
// Method (every step deterministic, no fitting):
//  1. 26-connected pieces of the mask. A bird skeleton in CT is mostly separate pieces (joints hold
//     cartilage and soft tissue, which the bone threshold drops); pieces below min_piece_mm3 are specks.
//     Holes the pieces enclose, up to max_hole_mm3, are filled as bone.
//  2. Pieces holding several bones are split at constrictions of the Euclidean distance transform (mm):
//     a merge-tree watershed floods from the distance maxima downward; two basins that meet are kept apart
//     only when the distance at their meeting point (the saddle, the half-width of the neck) is below
//     constriction_ratio times the smaller of their maxima (the half-width of the thinner bone) and at
//     least min_split_depth_voxels below it (the distance is quantised by the voxel size). A joint is such a
//     neck; the middle of a tapering bone is not. Neighbours across a jump of thickness (inscribed-ball
//     radius, thickness_jump_ratio) are not joined: a thin bone meeting a thick one without a neck.
//     Pieces that hold a landmark (BoneSeed) are split among their landmarks instead, by a seeded flood in
//     the order of the distance transform (each voxel goes to the landmark whose flood reaches it first),
//     and named after them: landmarks are trusted over the heuristics.
//  3. Body axes (BodyAxes): left from the midsagittal plane (given, or the principal plane about which the
//     mask mirrors best), anterior the long principal axis within that plane, signed toward the end whose
//     midline bone mass is larger (the skull outweighs the pygostyle), dorsal = anterior x left.
//  4. Names from position, size and the gaps between pieces (bone_naming.h states the rules).
//     A piece no rule names keeps name "" and a reason; an expected bone no piece matched is listed in
//     `missing` with the reason (which neighbour of the chain was absent or too far).
// Units: mm, LPS; label maps share the bone mask's geometry (cropped or not).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/plane.h"
#include "core/progress.h"

namespace ivorybill::rig {

// A named point that marks one bone (e.g. a 3D Slicer landmark placed inside it), mm LPS.
struct BoneSeed {
  std::string name;
  glm::dvec3 position{0.0};
};

struct BoneSeparationOptions {
  double min_piece_mm3 = 3.0;  // connected pieces smaller than this are specks, left unlabelled
  // The three values below are the rig pipeline's, measured together on the sample phantom (tucked, thin-
  // cortex mask with its pneumatic cavities filled; tests/rig/slow/wing_joints_automatic_phantom_slow_test.cpp,
  // docs/rig.md): the humeri hold 98–100 % of their voxels, the scapulae come apart from them, and radii, ulnae,
  // carpometacarpi and major digits are named right; with all three off the humerus is fragments and one piece
  // holds distal humerus, radius and ulna.
  // Background enclosed by the mask (6-connected, away from the volume's border) up to this volume is bone:
  // the marrow or air inside a cortex the threshold kept as a closed wall. 100 mm³ (see above): a bone's
  // marrow or the air the cavity filling left in it, well below the air sacs and lungs. 0: off.
  double max_hole_mm3 = 100.0;
  // A saddle narrower than this fraction of the thinner bone's half-width is a joint. 0.75: the phantom's
  // neck joints narrow to about half the vertebra's radius; a tapering long bone never forms a saddle.
  double constriction_ratio = 0.75;
  // The thinner maximum exceeds the saddle by this many voxel sizes (smallest spacing): distance values are
  // quantised by the grid, so a much shallower saddle is quantisation, not a neck. 0.6: see above.
  double min_split_depth_voxels = 0.6;
  double min_split_piece_mm3 = 8.0;  // a split-off part smaller than this goes back to its neighbour
  // Thin bone against thick bone: neighbouring voxels whose thickness (the inscribed-ball radius: the radius
  // of the largest ball inside the mask covering each, volume/inscribed_ball_radius.h) differs by more than
  // this ratio and by at least min_jump_voxels voxel sizes lie in different bones, constriction or not (a
  // scapula's blade at the humeral head; a folded forearm along the humerus, which joins it without a neck).
  // A tapering shaft changes thickness gradually. 0.7 (see above)
  // separates humerus, forearm and scapula once the pneumatic cavities are filled (pneumatic_cavities.h); it
  // also splits the skull (braincase vs bill), whose parts the naming joins again (bone_naming.h), and at fine
  // voxels the rims of flat rod ends. 0: off.
  double thickness_jump_ratio = 0.7;
  double min_jump_voxels = 0.8;
  // A part split off by a jump alone and smaller than this (voxels) goes back to its neighbour.
  double min_jump_piece_voxels = 150.0;
  // A limb piece whose centreline turns sharper than this is cut there (bend_split.h): bones that touch at a
  // joint with no gap at the scan's resolution. Off (0) by default: on the phantom family's true bone masks it
  // doubles the wing bones named (20 -> 35 of 48 at 70 deg), but on the sample phantom's CT a cut across the right
  // shoulder moves the right wrist's functional line from 0.8 to 1.7 voxels; the cut lies across the geodesic
  // level set, not yet at the articular constriction. 70 is the value measured (a tucked wing's folds turn about
  // 150 deg, knee and ankle 50-90).
  double bend_turn_deg = 0.0;
  double midline_fraction = 0.05;     // a piece whose centroid is within this fraction of the body length
                                      // of the midsagittal plane is a midline (axial) bone
  double max_joint_gap_mm = 8.0;      // bones of a chain (shoulder-humerus-forearm-hand-digits, hip-...-toes)
                                      // are at most this far apart (closest voxel centres)
  int cervical_count = 5;             // neck vertebrae named cervical_1 (posterior) ... cervical_N
  double max_seed_distance_mm = 5.0;  // a landmark farther than this from the mask marks a missing bone
  bool strict_seeds = false;          // true: such a landmark is an error instead of a `missing` entry
  std::string validate() const;       // "" or what is wrong
};

// The bird's axes in the scan (unit vectors, LPS) and where they were found.
struct BodyAxes {
  glm::dvec3 origin{0.0};  // mm LPS: the mask's centroid projected onto the midsagittal plane
  glm::dvec3 anterior{0.0, 0.0, 1.0}, left{1.0, 0.0, 0.0}, dorsal{0.0, 1.0, 0.0};
  double body_length_mm = 0.0;  // extent of the mask along `anterior` (1st to 99th percentile)
  Plane midsagittal;            // normal = left
  bool plane_given = false;
  std::string evidence;  // how anterior's sign was decided
  // (anterior, left, dorsal) coordinates of p relative to origin, mm.
  glm::dvec3 to_body(const glm::dvec3& p) const {
    const glm::dvec3 q = p - origin;
    return {glm::dot(q, anterior), glm::dot(q, left), glm::dot(q, dorsal)};
  }
  nlohmann::json to_json() const;
};

struct SeparatedBone {
  std::uint8_t label = 0;    // value in BoneSeparationResult::labels
  std::string name;          // "" when it could not be named
  std::string reason;        // which rule named it, or why none did
  bool from_seed = false;    // named by a landmark
  bool cut_at_bend = false;  // a part of a limb piece cut where its centreline turns (bend_split.h)
  std::int64_t voxel_count = 0;
  double volume_mm3 = 0.0;
  glm::dvec3 centroid{0.0};   // mm LPS
  glm::dvec3 body{0.0};       // centroid in body coordinates (anterior, left, dorsal), mm
  glm::dvec3 main_axis{0.0};  // unit, LPS: direction of largest extent
  double length_mm = 0.0;     // extent along main_axis
  double breadth_mm = 0.0;    // extent along the second principal axis (a rod's diameter, a fan's spread)
  std::array<std::int64_t, 3> bbox_min{0, 0, 0}, bbox_max{0, 0, 0};  // voxel index in labels, inclusive
  nlohmann::json to_json() const;
};

struct BoneSeparationResult {
  LabelMap labels;  // bone mask's geometry; 0 = no bone; bones[i].label == i + 1
  std::vector<SeparatedBone> bones;
  BodyAxes axes;
  std::vector<std::string> missing;   // "name: reason" for every expected bone no piece was given
  std::vector<std::string> warnings;  // landmarks used, pieces left unnamed, ...
  int connected_pieces = 0;           // 26-connected pieces >= min_piece_mm3, before splitting
  int split_pieces = 0;               // pieces after splitting at constrictions
  double dropped_mm3 = 0.0;           // volume of the specks below min_piece_mm3
  double filled_holes_mm3 = 0.0;      // volume of the enclosed holes filled (max_hole_mm3)
  double seconds = 0.0;

  const SeparatedBone* find(const std::string& name) const;  // nullptr when no bone has that name
  int named_count() const;
  nlohmann::json to_json() const;
};

// Splits and names the bones of `bone_mask` (nonzero = bone). `midsagittal`: the specimen's symmetry
// plane (surface::fit_symmetry_plane) or nullopt to estimate it from the mask. `seeds`: landmarks, one per
// bone, trusted over the heuristics. Throws ConfigError for bad options, InvalidInputError for an empty
// mask, a landmark name given twice or two landmarks on one voxel, and (strict_seeds)
// a landmark farther than max_seed_distance_mm from the mask, naming the landmark, its position and the
// distance; without strict_seeds that bone is listed in `missing` with the same words and is not guessed.
// A mask in more than 255 pieces (at least min_piece_mm3) keeps the 255 largest, the landmarks' first; a warning
// says how many were left unlabelled. CancelledError when progress asks to stop.
BoneSeparationResult separate_bones(const LabelMap& bone_mask, const std::optional<Plane>& midsagittal = std::nullopt,
                                    const std::vector<BoneSeed>& seeds = {}, const BoneSeparationOptions& options = {},
                                    const ProgressCallback& progress = {});

// One bone's 0/1 mask cropped to its bounding box grown by `margin` voxels (clipped to the label map), in
// the same physical placement: extract_isosurface on it (or on the HU volume masked by it) meshes that bone.
// Throws InvalidInputError when no voxel has the label.
LabelMap single_bone_mask(const BoneSeparationResult& result, std::uint8_t label, std::int64_t margin = 2);

// The names the naming rules use, in rig order (axial, then each side's girdle, wing and leg).
std::vector<std::string> expected_bone_names(int cervical_count = 5);

}  // namespace ivorybill::rig
