// A joint centre with its uncertainty (mm, LPS), as every centre estimator in src/rig returns it, and the
// types the fits share: the robust loss and the reasons a fit is not identifiable.
//
// An estimate that is not identifiable keeps `identifiable == false` and a `reason` that names the joint
// and what is missing ("12 points, 20 needed", "the patch covers a cap of half-angle 8 deg, 20 deg
// needed", ...). Its numbers are kept for diagnosis only: callers must not use them as a centre
// (throw_if_unidentifiable() turns the state into an exception the CLI reports).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace ivorybill::rig {

// Robust loss applied to the per-point residuals (mm). Points whose residual is far beyond `scale_mm`
// (stray voxels of a neighbouring bone, a cartilage rim) pull little. Huber: quadratic within the scale,
// linear beyond; Cauchy: log(1 + (r/s)^2), which also down-weights gross outliers' leverage.
enum class LossKind { none, huber, cauchy };
struct RobustLoss {
  LossKind kind = LossKind::cauchy;
  // Half a voxel of a 1 mm scan: a CT isosurface's noise is a fraction of a voxel (0.1-0.3 mm on the
  // phantom), while stray points of a neighbouring bone lie a voxel or more away.
  double scale_mm = 0.5;

  std::string validate() const;  // "" or what is wrong
};
LossKind loss_kind_from_string(const std::string& s);  // "none" | "huber" | "cauchy"; ConfigError otherwise
std::string to_string(LossKind kind);

// A centre estimate in the specimen frame (mm, LPS). `covariance` is the 3x3 covariance of `centre`
// (mm^2). Directions that the data do not determine carry `unidentified_variance_mm2` (and
// `identifiable` is false when any direction is undetermined).
struct CentreEstimate {
  std::string joint;           // e.g. "shoulder_left"
  std::string method;          // "sphere", "ellipsoid", "score", "combined", ...
  bool identifiable = false;   // false: do not use `centre` (see reason)
  std::string reason;          // why not identifiable ("" when identifiable)
  glm::dvec3 centre{0.0};      // mm LPS
  glm::dmat3 covariance{0.0};  // mm^2, symmetric (glm is column-major: covariance[j][i] = C(i, j))
  // Largest standard deviation over directions: sqrt of the largest eigenvalue of `covariance` (mm), the
  // conservative 1-sigma radius of the error ellipsoid's longest axis.
  double sd_mm() const;

  void throw_if_unidentifiable() const;  // SolverError("<joint>: <method> centre not identifiable: <reason>")
  nlohmann::json to_json() const;
};

// Variance given to a direction the data do not determine (10 m standard deviation): large enough that
// inverse-covariance weighting gives it no weight, finite so that the matrix stays usable.
inline constexpr double unidentified_variance_mm2 = 1e8;

// Inverse-covariance (information) weighting of independent estimates of the same centre:
//   C = (sum_i C_i^-1)^-1,  c = C sum_i C_i^-1 c_i.
// Directions with variance >= unidentified_variance_mm2 / 10 in an estimate contribute no information (a
// two-pose SCoRE line gives information only across its axis). Estimates marked unidentifiable but with
// a partly determined covariance (that line) are used for the directions they determine. The result is
// identifiable when the information matrix has full rank. `chi2` (in the result's reason when
// inconsistent) is the sum of the Mahalanobis distances^2 of the inputs to the combined centre over
// their determined directions; `max_chi2_per_dof` above 9 (3 sigma) marks the inputs inconsistent, and then
// the combined covariance is scaled by chi2 / dof (`covariance_scale`, the Birge ratio squared): the inputs
// disagree beyond their covariances and the sd says so.
struct CombinedEstimate {
  CentreEstimate estimate;
  double chi2 = 0.0;
  int dof = 0;  // determined directions summed over the inputs, minus 3
  bool consistent = true;
  double covariance_scale = 1.0;    // > 1 when the inputs were inconsistent
  std::vector<double> mahalanobis;  // per input: distance of its centre to the combined one, in its sigmas
  nlohmann::json to_json() const;
};
CombinedEstimate combine_estimates(const std::vector<CentreEstimate>& estimates, const std::string& joint = "");

// The estimate with every determined direction's sd raised to at least floor_mm (the covariance's eigenvalues
// clamped from below; undetermined directions keep their variance). A fit to voxel-face points is not more
// certain than the grid, whatever its residuals say. floor_mm <= 0 returns `e` unchanged.
CentreEstimate with_sd_floor(CentreEstimate e, double floor_mm);

// The largest sd across a line of unit direction `direction` (mm): sqrt of the largest eigenvalue of the
// covariance projected onto the plane normal to the line.
double sd_across(const glm::dmat3& covariance, const glm::dvec3& direction);

}  // namespace ivorybill::rig
