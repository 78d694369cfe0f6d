// Rigid registration of one bone between two scans (e.g. wings tucked -> spread): the rigid transform
// that carries the bone's points in the source scan onto its surface in the target scan (mm, LPS).
//
// Method: point-to-plane ICP (Chen & Medioni 1992). Each round matches every (transformed) source point
// to its closest point on the target mesh (surface::MeshDistanceField, a BVH) and solves for the transform
// minimising the robust sum of rho(n.(T p - q)^2) over the pairs, the rotation about the source centroid
// (conditioning). The rounds solve it linearised (linearised_rounds): Gauss-Newton steps on the 6x6
// normal equations in a rotation vector and a translation, weighted by the loss's rho' (IRLS), until a
// step gains less than 1e-6 of the cost (Ceres's function tolerance; such a step is not taken, so a pose
// at rest stays put): the same minimum of the same pairs as a Ceres solve, at a fraction of the cost.
// (Measured on the sample phantom's wing bones, tests/bench/rig_registration_bench: 15-21 ms a bone on
// one thread against 71-291 ms with a Ceres solve per round, the same accuracy.)
// The final round is a Ceres solve with the rotation as a unit quaternion on ceres::EigenQuaternionManifold
// over all points, which refines the converged pose and gives the covariance. Point-to-plane lets points
// slide along the surface, which two different tessellations of the same bone need, and converges in a
// few rounds. Pairs farther apart than max_correspondence_mm are left out (the bone's part that one scan
// cut off or fused with a neighbour); the robust loss handles the rest.
// Start: the caller's initial transform, else the identity and the four proper alignments of the
// source's and target's principal axes (a long bone's axes are distinct; their signs are not): the
// starts_kept (2) whose matches lie closest are run for up to start_rounds rounds each (fewer when a round
// moves one less than the pose tolerances) on an evenly strided subset of coarse_points points; after every round a
// start whose truncated mean squared match distance is prune_start_ratio times the best one's is dropped
// (start_is_hopeless); the best one is continued on all points to convergence (converge_every_start:
// each is run to convergence on all points, the best final fit is kept). A single start also settles on
// the subset first when there is one.
//
// Failure: SolverError naming the bone when the rounds do not converge, too few pairs overlap, or the
// final RMS is above max_rms_mm; InvalidInputError for empty or non-finite input; ConfigError for bad
// options.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/tri_mesh.h"
#include "rig/centre_estimate.h"
#include "rig/rigid_transform.h"

namespace ivorybill::surface {
class MeshDistanceField;
}

namespace ivorybill::rig {

struct RigidRegistrationOptions {
  std::string bone = "bone";                 // named in errors
  RobustLoss loss{};                         // Cauchy, 0.5 mm
  int max_iterations = 60;                   // ICP rounds
  int start_rounds = 3;                      // rounds run from each principal-axes start before choosing one
  double convergence_rotation_deg = 1e-4;    // stop when a round turns less than this ...
                                             // (or returns the pose to within these of two rounds before)
  double convergence_translation_mm = 1e-4;  // ... and moves the source centroid less than this
  // > 0: also converged when a round moves the source points by less than this (RMS, mm), whatever it turns
  // them: a bone that is nearly a body of revolution spins about its axis by a degree a round without
  // moving its surface, and would never meet the rotation tolerance.
  double convergence_displacement_mm = 0.0;
  double max_correspondence_mm = 5.0;     // pairs farther apart are not used
  int max_points = 4000;                  // source points used (evenly strided)
  double max_rms_mm = 1.0;                // final RMS point-to-plane distance of the used pairs above this: failure
  double min_overlap_fraction = 0.5;      // fraction of source points with a pair within max_correspondence_mm
  bool try_principal_axes_starts = true;  // without an initial transform
  // Of the starts (the initial or identity one and four principal-axes ones), the starts_kept whose matches
  // lie closest are run for start_rounds rounds; the best is continued (1-5).
  int starts_kept = 2;
  // true: each kept start is run to convergence instead and the lowest final truncated mean squared
  // distance wins (costs up to starts_kept times the rounds).
  bool converge_every_start = false;
  // The settled pose refined by Levenberg-Marquardt on the distance field itself (no fixed matches) before the
  // final round: the minimum of a continuous cost, not where the rounds stopped in a flat valley of it. With
  // converge_every_start every start is polished, and the lowest such cost wins.
  bool polish_on_field = false;
  // Rounds solved by the linearised Gauss-Newton/IRLS step (true) or by a Ceres solve each (false: the
  // method before; kept to compare). The final round is a Ceres solve either way.
  bool linearised_rounds = true;
  // Points of the evenly strided subset used to rank the starts and for their start rounds (0: all). The
  // chosen start is continued on all points.
  int coarse_points = 500;
  // > 0 (>= 1): after each start round, drop a start whose truncated mean squared match distance exceeds
  // this many times the best start's (and the loss scale squared). 0: every kept start runs start_rounds.
  double prune_start_ratio = 4.0;

  std::string validate() const;  // "" or what is wrong
};

struct RigidRegistrationResult {
  std::string bone;
  RigidTransform transform;   // source -> target, mm LPS
  double rotation_deg = 0.0;  // angle of transform.rotation
  // 1-sigma uncertainties from the Ceres covariance of the last round, scaled by the residual variance:
  // largest rotation sd (deg, about any axis) and largest sd of the translated source centroid (mm).
  double rotation_sd_deg = 0.0;
  double translation_sd_mm = 0.0;
  double rms_mm = 0.0;            // RMS point-to-plane distance over the pairs used
  double overlap_fraction = 0.0;  // source points paired within max_correspondence_mm
  int points_used = 0;
  int iterations = 0;     // ICP rounds of the chosen start
  int start = 0;          // 0: the initial transform or the identity; 1-4: principal-axes alignments
  int rounds_total = 0;   // ICP rounds over all starts (without the final Ceres round)
  int starts_pruned = 0;  // starts dropped as hopeless during the start rounds
  bool converged = false;
  double solve_ms = 0.0;

  nlohmann::json to_json() const;
};

// The start-pruning rule: a start whose truncated mean squared match distance (mm^2) is above both the
// loss scale squared and options.prune_start_ratio times the best start's is not worth more rounds. Always
// false when prune_start_ratio is 0.
bool start_is_hopeless(double score_mm2, double best_score_mm2, const RigidRegistrationOptions& options);

// source: the bone's points in the source scan (#P, mm LPS); target: the bone's surface in the target
// scan. initial: a transform to start from (source -> target).
RigidRegistrationResult register_rigid(const std::vector<glm::dvec3>& source, const TriMesh& target,
                                       const RigidRegistrationOptions& options = {},
                                       const std::optional<RigidTransform>& initial = std::nullopt);

// The same against a distance field built once (a whole skeleton's surface that many bones are registered
// to), from the given starts (at least one; the starts_kept closest are run as above). ConfigError without a start.
RigidRegistrationResult register_rigid(const std::vector<glm::dvec3>& source, const surface::MeshDistanceField& target,
                                       const RigidRegistrationOptions& options,
                                       const std::vector<RigidTransform>& starts);

}  // namespace ivorybill::rig
