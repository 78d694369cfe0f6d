// Geometric joint centres from separated bones: per joint of a table, the articular patch of the fitted
// bone(s) facing the adjacent bone(s) (articular_patches.h), then a fit.
//  - ball (shoulder): an ellipsoid on the humeral head's patch (the head is egg-shaped, thesis 2.3.3).
//  - hinge (elbow, wrist): a sphere on the fitted bone's end cap at the joint (the humerus's distal condyles,
//    the carpometacarpus's proximal end), when that end is complete in the mask; else a cylinder on the
//    contact patch; where the long axes cross (hinge_axes_fallback) when no cylinder fits or the crossing's
//    sd is the smaller (the fit report keeps the cylinder's sd, contact_cylinder_sd_mm). A cylinder
//    gives an axis line, not a point: the centre is the axis point nearest the patch's centroid, and its
//    variance along the axis is that of a uniform spread over the patch's axial extent (extent^2 / 12),
//    the honest uncertainty of "somewhere across the condyles". The fit starts from the flexion plane's
//    normal, main_axis(bone) x main_axis(adjacent), when the bones are not nearly parallel: the shaft
//    next to the condyles is a cylinder too, along the bone, and a start along it would settle there.
// An end cap's faces against another bone's label (cut faces, where the separation parted touching bones) can bias
// its sphere: the centre is its free surface's when the two fits differ by more than twice that one's sd.
// A joint whose bones are absent, whose patch is empty or whose fit is degenerate gives a CentreEstimate
// with identifiable == false and the reason ("l_humerus not found in the bone mask"). Units: mm, LPS.
#pragma once

#include <string>
#include <vector>

#include "rig/articular_patches.h"
#include "rig/bone_separation.h"
#include "rig/centre_estimate.h"
#include "rig/ellipsoid_fit.h"
#include "rig/hinge_fit.h"
#include "rig/sphere_fit.h"

namespace ivorybill::rig {

enum class JointKind { ball, hinge };
std::string to_string(JointKind kind);

struct JointSpec {
  std::string joint;  // "l_shoulder", as the phantom's truth names joints
  JointKind kind = JointKind::ball;
  std::vector<std::string> bones;     // fitted: the patch lies on these bones' surfaces
  std::vector<std::string> adjacent;  // the bones across the joint
  // End-cap hinge centre (JointCentreOptions::hinge_end_cap_fraction): the cap is taken at the end of the
  // fitted bones farther from these bones (the humerus's distal end is the one away from the girdle); empty:
  // the end whose cap comes closest to the adjacent bones' surface.
  std::vector<std::string> far_from{};
  // ... or at the end nearer these bones' centroid (the humeral head is the end toward the girdle). far_from wins.
  std::vector<std::string> near_to{};
};

// Shoulder, elbow and wrist of both wings: l_shoulder (ball: l_humerus vs l_coracoid + l_scapula),
// l_elbow (hinge: l_humerus vs l_radius + l_ulna), l_wrist (hinge: l_carpometacarpus vs l_radius + l_ulna:
// the hand's proximal end is one bone's end, where the forearm's two distal ends are often split and merged),
// and the r_ ones.
std::vector<JointSpec> default_joint_table();

struct JointCentreOptions {
  std::vector<JointSpec> joints = default_joint_table();
  // Hinges: contact within 4 mm, within 10 mm of the bones' closest ends (a condyle is 3-5 mm in radius; the
  // ends from centroid and extent are off by a few mm). The ball's patch: the humeral head's points within 6 mm
  // of the girdle bones, grown 3 mm over the head, wide enough to take most of it (sample phantom, shoulders
  // against the truth: 4 mm 1.62/1.41 mm, 6 mm 1.00/1.12, 8 mm 0.87/0.65; on the coarser tiny preset 7 mm
  // already reaches past the head, l_shoulder 5.4 mm off).
  ArticularPatchOptions ball_patch{6.0, 3.0, 10.0};
  ArticularPatchOptions hinge_patch{4.0, 0.0, 10.0};
  // Ball joints: the ellipsoid, and the sphere as the fallback when the ellipsoid is not identifiable
  // (a small head at 1 mm voxels holds too few points for 9 parameters).
  EllipsoidFitOptions ellipsoid{};
  SphereFitOptions sphere{};
  bool sphere_fallback = true;
  HingeFitOptions hinge{};
  // Surface points closer than this many voxels (mean spacing of the separation's label map) have correlated
  // errors: each fit whose own correlation_length_mm is 0 gets this length, and its covariance is inflated by
  // the residuals' design effect (fit_support.h). Two voxels: the scanner's blur (PSF sigma ~0.5 voxel, so
  // +-1.5 voxels of support) and the mask's staircase, which shifts the six face points of a voxel together.
  // 0: points independent.
  double correlation_length_voxels = 2.0;
  // Added to every identifiable centre's covariance: diag(spacing^2 / 12), the variance of a position uniform
  // over a voxel. A mask puts each surface on voxel faces; over a patch a few voxels across (a 4 mm humeral
  // head at 1 mm voxels) that quantisation error is coherent — the whole patch sits up to half a voxel off
  // together — so no residual statistic can see it, yet it moves the centre as much. false: not added.
  bool voxel_quantisation = true;
  // Hinge joints: > 0 replaces the contact patch and cylinder by a sphere fitted to the fitted bones' surface
  // (one body: the radius and ulna end together at the wrist) within this fraction of the longest one's length
  // (along the largest one's main axis) of their extreme at the joint's end — the condyles, whose centre is
  // the hinge's. In a folded wing the forearm lies along the
  // humerus and touches its shaft, so the contact patch holds shaft, which a cylinder fit follows (sample
  // phantom: elbows 4.2 and 67 mm off); the end cap does not (1.0 mm). Needs an adjacent bone in the
  // separation. 0.12: a 66 mm humerus's last 8 mm, its condyles (radius ~2.6 mm) and the shaft's end; 0: off.
  double hinge_end_cap_fraction = 0.12;
  // An end cap is a complete bone end: a half-angle of at least this seen from the sphere's centre (a closed
  // end wraps well past 90 deg; sample phantom: 146 and 152 deg on the filled humeri, where the centre is right,
  // 51-138 deg on humeri the mask holds in patches and 128 deg on one whose distal end went to another piece,
  // all 4-18 mm off) ...
  double end_cap_min_half_angle_deg = 140.0;
  // ... and at least this fraction of the face points a closed end of the fitted radius would give (0.91 and
  // 1.04 on the filled humeri; 0.45-0.78 on fragments). The margins are a few degrees and percent: measured on
  // one phantom, not a law.
  double end_cap_min_coverage = 0.85;
  // Ball joints: > 0 fits a sphere to the humerus's surface within this fraction of its length of its extreme
  // toward the girdle (JointSpec::near_to) — the humeral head — instead of an ellipsoid to the contact patch; the
  // contact patch when the cap is incomplete. In a folded wing the humerus lies along the scapula, and its contact
  // patch holds shaft beside the head, which pulls the centre toward the elbow. Over the phantom family (20
  // variants): 19 of 37 shoulders within 1.5 voxels, median 1.43 voxels, with the contact patch; 26 of 38, median
  // 1.16, with the cap. 0.10: the head's radius is about 0.064 of the humerus's length (4.2 of 66 mm in the bundled
  // specimen), so the cap holds the whole head and the start of its neck; 0.08 and 0.12 gave 22 and 24 shoulders
  // within 1.5 voxels. A sphere rather than an ellipsoid: the ellipsoid's extra freedom follows the neck along the
  // bone. 0: off.
  double ball_end_cap_fraction = 0.10;
  // A ball's cap is complete when its sphere spans at least this half-angle (the head and its neck: 107-146 deg
  // over the family's humeri; a fragment at the head 82 deg, 18 mm off) and holds at least end_cap_min_coverage
  // of a hemisphere's face points (the cap reaches past the head's equator).
  double ball_cap_min_half_angle_deg = 100.0;
  // Hinge joints whose contact patch gives no centre (no contact within contact_mm — a wrist whose carpal bones
  // are below the scan's resolution — or a degenerate cylinder): the centre is where the long axes of the
  // fitted bones (their mean line) and of the adjacent bones cross (midpoint of their closest approach),
  // when they meet at more than 15 deg. Its sd: half the lines' closest distance (they should meet) in
  // quadrature with the spread of the single fitted bones' axes about the point. false: off.
  bool hinge_axes_fallback = true;
  std::string validate() const;  // "" or what is wrong
};

// Per joint of the table, in its order: the patch found and the fit made.
struct JointCentreDetail {
  JointSpec spec;
  ArticularPatch patch;
  CentreEstimate estimate;
  std::string fit;            // "ellipsoid", "sphere", "cylinder", "" when no fit was made
  nlohmann::json fit_report;  // the fit's to_json() (radius, residuals, arc...), null when none was made
  nlohmann::json to_json() const;
};

std::vector<JointCentreDetail> geometric_joint_centre_details(const BoneSeparationResult& separation,
                                                              const JointCentreOptions& options = {});

// The estimates alone (estimate.joint = spec.joint), one per joint of the table. ConfigError for invalid
// options; missing bones and degenerate patches are unidentifiable estimates, never exceptions.
std::vector<CentreEstimate> geometric_joint_centres(const BoneSeparationResult& separation,
                                                    const JointCentreOptions& options = {});

}  // namespace ivorybill::rig
