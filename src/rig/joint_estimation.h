// Joint estimation: every joint of the rig from the separated bones, in one call.
//  1. Geometric centres of the wing joints (joint_centres.h): fits to the articular surfaces.
//  2. With a second scan in another pose: each wing bone found in that scan's bone mask by registration down
//     the wing's chain (pose_tracking.h), then per joint the functional estimate from the relative motion of
//     its two bones — SCoRE for the shoulder, SARA for the elbow and wrist (functional_joints.h). Two poses
//     give one relative rotation, which fixes only the joint's axis: the functional estimate is a line.
//  3. Geometric and functional estimates combined by their covariances (centre_estimate.h), each input's sd
//     floored first; a hinge whose geometric fit found nothing gets its place along the functional axis from
//     the midpoint of its bones' closest ends, with a stated sd along the axis.
//  4. Wings whose humerus or radius between the combined centres is no bone are withdrawn (wing_plausibility.h).
//  5. The joints no articular fit reaches (neck, head, tail, digits, legs, end sites): placed by rules from the
//     first scan's bones (rule_joints.h).
// Each joint is one JointRecord holding all of its estimates; `combined` is the one to use.
// Units: mm, LPS (the first scan's frame).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"
#include "rig/bone_separation.h"
#include "rig/centre_estimate.h"
#include "rig/joint_centres.h"
#include "rig/pose_tracking.h"
#include "rig/rule_joints.h"

namespace ivorybill::rig {

struct JointEstimationOptions {
  JointCentreOptions geometric{};
  RuleJointOptions rules{};
  // A bone registration between the poses whose final RMS point-to-plane distance exceeds this has failed.
  // Unset: one voxel of the coarser scan (the geometric mean of its spacings). Two grids cut a bone's surface
  // into different staircases: a bone that matches fits to 0.3-0.6 of a voxel, and to 0.9 where one scan's mask
  // lost part of it; a wrong match the overlap and dislocation tests of pose tracking catch.
  std::optional<double> registration_max_rms_mm;
  // Smallest sd of a registered bone's position at the joint, mm: the voxel quantisation of both scans' masks,
  // which the registration's own covariance does not see.
  double registration_sd_floor_mm = 0.25;
  // In the combination no determined direction of an estimate has an sd below this, mm (half a voxel of a 1.2 mm
  // scan: fits to voxel-face points are not more certain than the grid).
  double combine_sd_floor_mm = 0.6;
  // A hinge whose geometric fit found no condyles: its centre along the functional axis from the midpoint of the
  // bones' closest ends, with this sd along the axis, mm (about the half-width of a condyle pair); 0: no centre
  // for such a hinge.
  double hinge_prior_sd_mm = 3.0;
  std::string validate() const;  // "" or what is wrong
};

// The functional half of a fitted joint (a second pose was given).
struct FunctionalEstimate {
  bool ran = false;         // false: its bones were not both found in the second scan, or the fit failed
  std::string parent_bone;  // the tracking links moving relative to each other ("" when the chain lacks one)
  std::string child_bone;   // ("l_radius+l_ulna": one body)
  std::vector<std::string> parent_moved, child_moved;  // the first scan's bones of each (TrackedBone::moved)
  std::string prior;        // what picked the reported point on a line: "geometric centre", ...
  double pose_sd_mm = 0.0;  // the two registrations' sd at the joint, floored, in quadrature
  CentreEstimate estimate;  // the line's point nearest the prior (identifiable false for a line), or a point
  std::optional<glm::dvec3> line_direction;  // unit, when the estimate is a line
  double sd_across_mm = 0.0;                 // sd across the line (of the point when it is one)
  double fit_ms = 0.0;
  nlohmann::json fit_report;                 // the SCoRE / SARA report (null when not run)
  std::optional<glm::dvec3> bone_end_prior;  // the hinge prior's point, when the combination used it
  double bone_end_prior_sd_mm = 0.0;         // its sd along the axis
  // What joints.json shows: the estimate, what it determines (line, point, nothing), the bones, their
  // registrations (from `tracking`) and the fit's report.
  nlohmann::json to_json(const PoseTrackingResult& tracking) const;
};

enum class JointOrigin {
  fitted,  // a geometric fit to the articular surfaces (and, with a second pose, a functional estimate)
  rule,    // placed by a rule (rule_joints.h)
};

struct JointRecord {
  std::string joint;  // as the phantom's truth and rig_model.h name joints: "l_elbow", "neck_2"
  JointOrigin origin = JointOrigin::fitted;
  JointKind kind = JointKind::ball;              // fitted joints: ball or hinge
  CentreEstimate geometric;                      // the fit, or the rule's placement
  std::optional<JointCentreDetail> fit;          // fitted joints: the patch and the fit made
  std::optional<FunctionalEstimate> functional;  // fitted joints with a second pose
  CentreEstimate combined;                       // the centre to use (= geometric without a functional estimate)
  nlohmann::json combination;                    // the inputs used, chi2, consistency
  std::string kind_name() const;                 // "ball", "hinge" or "rule"
};

// A bone length between two combined centres: the humerus (shoulder to elbow) and radius (elbow to wrist) of
// each wing. The sd is the two centres' uncertainty along the bone, sqrt(d^T (C_a + C_b) d).
struct BoneLength {
  std::string bone, from, to;
  double length_mm = 0.0, sd_mm = 0.0;
};

struct SecondPoseTracking {
  std::string name;  // names the second scan in reasons ("the second pose (spread.nrrd)")
  std::vector<TrackingLink> chain = default_wing_chain();  // the links, parents first
  PoseTrackingResult tracking;           // each link's registration; the second scan's voxels per bone
  double registration_max_rms_mm = 0.0;  // the limit applied
  double seconds = 0.0;
  const TrackedBone* bone(const std::string& link) const;  // nullptr when the chain has no such link
  // Why a link cannot serve a functional fit ("l_humerus not found in <name>: <reason>"), "" when it can.
  std::string problem(const std::string& link) const;
};

struct JointEstimation {
  std::vector<JointRecord> joints;  // the wing joints of the table, then the joints placed by rules
  std::optional<SecondPoseTracking> second_pose;
  // The rig's root, which no fit gives: the centroid of the sternum piece (of the thoracic spine's when the
  // sternum is not found), the torso's centre of bone mass. Unset when neither is found.
  std::optional<glm::dvec3> root;
  std::string root_source;            // "centroid of the sternum piece"; "" without a root
  std::vector<std::string> warnings;  // inconsistent estimates, withdrawn wings
  double geometric_ms = 0.0, rule_ms = 0.0;

  const JointRecord* find(const std::string& joint) const;  // nullptr when absent
  // The identifiable combined centres by joint name.
  std::map<std::string, glm::dvec3> centres() const;
  // centres() and "root" (when found): what build_rig (rig_model.h) takes.
  std::map<std::string, glm::dvec3> rig_centres() const;
  std::vector<std::string> unidentifiable() const;  // joint names, in order
  std::vector<BoneLength> bone_lengths() const;     // the spans whose two centres are identifiable
  // Each identifiable centre carried into the second scan by its parent bone's motion (the shoulder by the
  // torso's): where the joint is in that scan. Empty without a second pose.
  std::map<std::string, glm::dvec3> second_pose_centres() const;
  // {"joints": {name: {centre, sd_mm, kind, geometric, functional, combined, combination, ...}},
  //  "bone_lengths": {...}, "fits": {name: the geometric fit's detail}}: the body of joints.json.
  nlohmann::json to_json() const;
};

// `separation`: the first scan's bones. `second_pose_mask`: the second scan's bone mask (nonzero: bone; its own
// grid, which must be in the same LPS frame as the first scan's), or nullptr for one scan. `second_pose_name`
// names that scan in the reasons a bone is not found there. ConfigError for invalid options; a joint whose
// bones are missing or whose fit is degenerate is an unidentifiable estimate with its reason, never an
// exception. CancelledError when progress asks to stop.
JointEstimation estimate_joints(const BoneSeparationResult& separation, const LabelMap* second_pose_mask,
                                const JointEstimationOptions& options = {}, const ProgressCallback& progress = {},
                                const std::string& second_pose_name = "the second pose");

// Sets r.combined and r.combination from r.geometric and r.functional (estimate_joints calls it for every fitted
// joint): inverse-covariance weighting over the directions each determines; a hinge whose two estimates leave its
// centre open along the functional axis also takes the bone-end prior there (hinge_prior_sd_mm), a ball does not.
// Returns a warning when the inputs disagree, else "".
std::string combine_joint_estimates(JointRecord& r, const BoneSeparationResult& separation,
                                    const JointEstimationOptions& options = {});

}  // namespace ivorybill::rig
