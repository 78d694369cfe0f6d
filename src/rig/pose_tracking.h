// Finding the bones of one scan in a second scan of the specimen in another pose (wings tucked -> spread),
// without separating the second scan's skeleton: each bone's surface points from the first scan are
// registered to the second scan's whole bone surface, down the limb chain from the torso.
//
// Why not separate the second scan too: at 1 mm voxels an opened joint leaves no gap between its bones (the
// spread sample phantom's left coracoid merges with the furcula, the forearms with the distal humeri), so its
// pieces and names differ from the first scan's and a bone-to-bone registration has no target. The whole
// surface is the same in both scans but for the pose.
//
// The torso is registered as one body with the bones rigid with it (the pectoral girdle and the thoracic spine:
// `rigid_with_torso`, those the first scan holds): a sternum alone is a plate that slides in its plane.
// Target: the second scan's bone mask minus what the bones found so far explain: once found, each bone is
// carried into the second scan by its motion and its voxels are taken out, so the humeral head is not drawn to
// the coracoid it touches, nor the forearm to the humerus's condyles. Each bone's target is the surface of what
// is left within its reach (the farthest of its points from its pivot, plus 10 mm), as one mesh.
//
// Spin: a long bone's turn about its own axis is what its surface fixes least. When the surface fits alike at every
// turn (a bone as round as the scan sees it), a hinge's child is given the turn that twists it least relative to
// its parent (TrackingLink::least_twist): the relative rotation is then the swing that carries the bone's axis from
// one pose to the other, about an axis across it, as a hinge moves it. Other bones keep the registration's spin and
// report it undetermined.
//
// Starts: a bone hangs from its parent at a joint. With the parent's motion P found and the joint's centre
// J in the first scan (a geometric estimate), the bone's pose in the second scan is P(J) plus a rotation about
// it: the rotations that turn the bone's direction from J (towards its centroid) onto `directions` directions
// spread over the sphere (Fibonacci lattice), each with `spins` turns about that direction, and P itself (the
// joint unmoved). Every start is scored on `score_points` of the bone's points (truncated mean squared
// distance to the surface); the `starts_refined` best go to the registration (rigid_registration.h: its
// starts_kept best of them are run, the best continued). The torso (no parent) starts where it was: the
// specimen lies alike in both scans.
//
// A failure (a bone missing from the first scan, its parent not found, a registration that does not converge,
// fits poorly or pulls the bone off its joint) is reported per bone with the reason; its children are then not
// tracked either.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "rig/bone_separation.h"
#include "rig/rigid_registration.h"

namespace ivorybill::rig {

struct TrackingLink {
  std::vector<std::string> bones;  // moved as one body (the radius and ulna of a forearm)
  std::string parent;              // the link it hangs from ("" for the torso)
  std::string joint;               // the joint it hangs at (a key of the pivots map)
  // A hinge turns its child across the child's long axis. When the scan cannot tell the child's spin about that
  // axis (PoseTrackingOptions::min_spin_contrast_voxels), the spin that twists it least relative to its parent
  // is taken instead of whichever the surface happens to favour.
  bool least_twist = false;
  // Moved instead when a bone of `bones` is not in the first scan and these all are: the radioulna, a forearm
  // whose radius and ulna are one piece. The link keeps its name.
  std::vector<std::string> or_else = {};
  std::string name() const;  // the bones joined by '+': "l_radius+l_ulna"
};

// The torso (sternum), and per wing humerus (shoulder), radius+ulna (elbow), carpometacarpus (wrist); the forearm and
// the hand hang at hinges (least_twist).
std::vector<TrackingLink> default_wing_chain();
// Bones carried with the torso: thoracic spine, synsacrum (fused with the last thoracic vertebrae and the pelvis),
// furcula, coracoids and scapulae.
std::vector<std::string> default_rigid_with_torso();

// The registration settings for bones at `voxel_mm` (mean voxel size): converged when a round turns the bone
// less than 0.01 deg and moves its centroid less than a hundredth of a voxel, or moves its points less than a
// twentieth of one (RMS) — staircase surfaces of two grids keep point-to-plane ICP creeping below that, along
// the shaft and about the axis of a long bone (a hundredth: 25-80 ms per bone from the sample's CT masks against
// 18-53 ms, and no more accurate there); 1500 of the bone's points (strided; 4000: up to 53 ms a bone, 1500: up to
// 41 ms, the lines as close); up to 100 rounds; the 5 closest starts get 10 rounds each to
// settle a nearly round bone's spin before the best is continued. A fit above max_rms_mm fails, and so does one
// with less than three quarters of its points within 5 mm of the surface: the bones found on five noise seeds of
// the sample phantom have 0.84-1.0 of them there, a humerus missing from the tiny phantom's second scan, fitted
// to its neighbours at 0.92 voxel RMS, 0.61.
RigidRegistrationOptions bone_registration_options(double voxel_mm, double max_rms_mm);

struct PoseTrackingOptions {
  RigidRegistrationOptions registration{};
  int directions = 256;    // start directions over the sphere
  int spins = 8;           // turns about each direction
  int score_points = 100;  // bone points used to rank the starts
  int starts_refined = 8;  // starts handed to the registration
  // A bone whose registration carries its pivot farther than this from where its parent carries it is not found
  // (a joint does not come apart; the pivot, a geometric estimate 1-2 mm off the true centre, moves up to about
  // twice that under a large joint rotation).
  double max_dislocation_mm = 5.0;
  // A bone's spin about its own long axis is determined when the RMS distance of its points to the surface, over
  // 72 turns of 5 deg about that axis, varies by at least this many voxels (of the second scan: the geometric mean
  // of its spacings).
  // Below it the bone is as round as the scan sees it. From the sample phantom's CT masks (noise seeds 1-3) the
  // hands vary by 0.08-0.17 voxel, and on seed 1 fit best 60 and 170 deg off their true spin; the forearms (two
  // bones side by side) vary by 0.47-0.94 voxel and fit within half a degree on seed 1. On the true bone labels the
  // hands vary by 0.35-0.37 voxel.
  double min_spin_contrast_voxels = 0.3;
  // A bone whose registered surface lies for more than this fraction beside bones found before it (their voxels in
  // the second scan within one voxel of its points) is not found: it fits their partial-volume rim, which stays in
  // the targets (explain, pose_tracking.cpp), not a bone of its own. A bone found touches its parent only at the
  // joint. 1: off.
  double max_on_found_fraction = 0.3;
  std::string validate() const;
};

struct TrackedBone {
  std::string bone;                // TrackingLink::name()
  std::vector<std::string> moved;  // the first scan's bones moved as this body (the link's, or its or_else)
  bool ok = false;
  std::string reason;                    // why not
  RigidRegistrationResult registration;  // first scan -> second scan
  glm::dvec3 centroid{0.0};              // first scan, mm
  int starts = 0;                        // starts scored
  // The spin about the bone's long axis (principal axis of its points through their mean): the RMS variation
  // over turns about it (mm), whether that determines it, and the turn applied for least twist (deg; 0: none).
  double spin_contrast_mm = 0.0;
  bool spin_determined = true;
  double spin_turn_deg = 0.0;
  double on_found_fraction = 0.0;  // of its registered points beside bones found before it
  double seconds = 0.0;
  nlohmann::json to_json() const;
};

struct PoseTrackingResult {
  std::map<std::string, TrackedBone> bones;  // one per link, by TrackingLink::name()
  // The second scan's voxels each found bone explains, labelled as in the first scan's separation (the torso's
  // rigid companions too); 0 elsewhere. The second scan's geometry.
  LabelMap labels;
};

// first: the first scan's separated bones; second_mask: the second scan's bone mask (non-zero: bone);
// pivots: joint centres in the first scan, mm LPS, by joint name; rigid_with_torso: bones carried by the
// chain's first link (the torso). Links whose parent comes later, or is not in `chain`, are an
// InvalidInputError naming them.
PoseTrackingResult track_bones(const BoneSeparationResult& first, const LabelMap& second_mask,
                               const std::vector<TrackingLink>& chain, const std::map<std::string, glm::dvec3>& pivots,
                               const std::vector<std::string>& rigid_with_torso = default_rigid_with_torso(),
                               const PoseTrackingOptions& options = {});

}  // namespace ivorybill::rig
