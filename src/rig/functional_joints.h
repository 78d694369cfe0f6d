// Functional joint estimates from the relative motion of two adjacent bones over several poses (e.g.
// the specimen scanned with wings tucked and spread; the bone poses from rigid_registration):
// - SCoRE, the symmetrical centre of rotation estimation (Ehrig et al. 2006, J. Biomech. 39:2798): the
//   point fixed in both bones' frames, c_A and c_B minimising sum_k |T_A^k c_A - T_B^k c_B|^2 (linear least
//   squares over the 3K equations [R_A^k, -R_B^k] (c_A, c_B) = t_B^k - t_A^k).
// - SARA, the symmetrical axis of rotation approach (Ehrig et al. 2007, J. Biomech. 40:2150): for a hinge
//   the same system has a one-dimensional null space; its direction (a in A, b in B, R_A a = R_B b in
//   every pose) is the hinge axis, the least-squares solution across it a point on the axis.
//
// Frames: pose k of a bone is the rigid transform from the bone's own frame to the specimen frame (mm,
// LPS) in scan k. With the reference scan's frame as every bone's own frame (T^ref = identity), the
// results are in the reference scan's specimen frame. Results are given in the reference pose's specimen
// frame (the mean of T_A^ref c_A and T_B^ref c_B) and in each bone's frame.
//
// Identifiability: two poses give one relative rotation, which fixes only its axis: SCoRE's centre is
// then a line (any point on the rotation axis is fixed in both frames). This is reported, not hidden: the
// estimate is marked unidentifiable, its point is the line's point closest to the prior (e.g. the
// geometric sphere-fit centre), and its covariance has unidentified_variance_mm2 along the line, so that
// combine_estimates() takes only its across-axis information. The same holds for three or more poses
// whose relative rotations share an axis (a hinge). Relative rotations all below min_rotation_deg leave
// nothing identifiable.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "rig/centre_estimate.h"
#include "rig/rigid_transform.h"

namespace ivorybill::rig {

struct FunctionalJointOptions {
  std::string joint = "joint";      // named in reasons and errors
  int reference_pose = 0;           // the pose whose specimen frame the results are given in
  std::optional<glm::dvec3> prior;  // specimen frame of the reference pose, mm: picks the point on a line
  double min_rotation_deg = 5.0;    // largest relative rotation between poses below this: nothing determined
  // A direction whose singular value is below rank_tolerance times the largest is undetermined (exact
  // degeneracy: two poses, coaxial rotations).
  double rank_tolerance = 1e-6;
  // A point (SCoRE) whose sd along its worst direction exceeds this is treated as a line (nearly coaxial
  // rotations), mm.
  double max_sd_mm = 5.0;
  // A priori sd of each pose equation (mm): the error of T_A^k c - T_B^k c from the registrations (e.g.
  // sqrt(translation_sd^2 + (rotation_sd_rad * distance to the bone centroid)^2)). The residual variance
  // is used when larger; with few equations (two poses leave one degree of freedom) set this.
  double pose_sd_mm = 0.0;
  // SARA: smallest / second-smallest singular value above this means the motion has no fixed axis (not a
  // hinge): the axis is not identifiable.
  double max_hinge_ratio = 0.2;

  std::string validate() const;  // "" or what is wrong
};

struct ScoreResult {
  // Centre in the reference pose's specimen frame (mm LPS) with its covariance. For a line (two poses or
  // coaxial rotations) identifiable is false, the centre is the line's point closest to the prior (or to
  // the frame origin without a prior) and the variance along the line is unidentified_variance_mm2.
  CentreEstimate estimate;
  bool line_only = false;            // the data determine a line (the rotation axis), not a point
  glm::dvec3 line_direction{0.0};    // unit, reference-pose specimen frame (when line_only)
  glm::dvec3 centre_in_parent{0.0};  // c_A, parent bone frame
  glm::dvec3 centre_in_child{0.0};   // c_B, child bone frame
  double rms_mm = 0.0;               // RMS over poses of |T_A^k c_A - T_B^k c_B| / sqrt(3), per coordinate
  double residual_sd_mm = 0.0;       // sd used to scale the covariance
  double max_relative_rotation_deg = 0.0;
  int poses = 0;
  std::vector<double> singular_values;  // of the 3K x 6 system, descending
  nlohmann::json to_json() const;
};

struct SaraResult {
  std::string joint;
  bool identifiable = false;  // the axis (a line) is determined
  std::string reason;
  glm::dvec3 axis{0.0, 0.0, 1.0};  // unit, reference-pose specimen frame; largest-magnitude component > 0
  glm::dvec3 point{0.0};           // on the axis, closest to the prior (or the frame origin), mm LPS
  glm::dvec3 axis_in_parent{0.0}, axis_in_child{0.0};  // unit, bone frames
  glm::dmat3 point_covariance{0.0};                    // across the axis (mm^2); nothing along it
  double point_sd_mm = 0.0;                            // sqrt of its largest eigenvalue
  // RMS angle between each pose's relative rotation axis and the fitted axis (degrees): 0 for an ideal
  // hinge; with two poses there is one relative rotation and this is 0 by construction.
  double axis_spread_deg = 0.0;
  // Smallest / second-smallest singular value: near 0 for a hinge; near 1 when the motion has no fixed
  // axis (a ball joint's motion: use SCoRE).
  double hinge_ratio = 0.0;
  double rms_mm = 0.0;
  double max_relative_rotation_deg = 0.0;
  int poses = 0;

  CentreEstimate line_estimate() const;  // point with unidentified variance along the axis
  void throw_if_unidentifiable() const;  // SolverError("<joint>: SARA axis not identifiable: ...")
  nlohmann::json to_json() const;
};

// parent_poses[k], child_poses[k]: the two bones' transforms in pose k (bone frame -> specimen frame).
// InvalidInputError when the lists differ in length, hold fewer than 2 poses, or a rotation is not
// orthonormal; ConfigError on invalid options. Degenerate motion gives an unidentifiable result.
ScoreResult score_centre(const std::vector<RigidTransform>& parent_poses,
                         const std::vector<RigidTransform>& child_poses, const FunctionalJointOptions& options = {});
SaraResult sara_axis(const std::vector<RigidTransform>& parent_poses, const std::vector<RigidTransform>& child_poses,
                     const FunctionalJointOptions& options = {});

}  // namespace ivorybill::rig
