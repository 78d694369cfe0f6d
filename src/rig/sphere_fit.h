// Ball-joint centre from an articular surface patch (e.g. the humeral head, the acetabulum): a sphere
// fitted to the patch's points (mm, LPS) by geometric least squares with Ceres.
//
// Model: residual_i = |p_i - c| - r, the orthogonal distance of the point to the sphere (not the
// algebraic |p - c|^2 - r^2, which weighs points by their radius and biases the centre toward the patch
// on partial caps). Start: the closed-form algebraic (Kasa) fit, which is unbiased enough to converge from.
// A robust loss (RobustLoss, mm) keeps stray points from pulling the centre.
//
// Identifiability: a cap of a sphere determines its centre poorly when it is nearly flat. The fit is
// marked unidentifiable (never a number passed off as valid) when: fewer than min_points points; the
// points are collinear or coplanar (smallest principal extent below min_thickness_fraction of the
// largest); the points cover a cap of half-angle below min_cap_half_angle_deg seen from the fitted centre;
// the covariance is rank-deficient; or the centre's sd exceeds max_sd_mm.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "rig/centre_estimate.h"

namespace ivorybill::rig {

struct SphereFitOptions {
  std::string joint = "joint";           // named in reasons and errors
  RobustLoss loss{};                     // Cauchy, 0.5 mm
  int min_points = 20;                   // 4 parameters; fewer points cannot show the noise level
  double min_cap_half_angle_deg = 15.0;  // cap half-angle (95th percentile of point angles from the mean direction)
  double min_thickness_fraction = 0.01;  // smallest / largest principal sd of the points (coplanar below)
  double max_sd_mm = 5.0;                // centre sd (sd_mm) above this: not identifiable
  int max_iterations = 50;               // Ceres iterations
  // Residuals of points closer than this are taken as correlated and the covariance is inflated by their
  // design effect (fit_support.h: correlation_inflation); 0: points independent. Voxel-mask surfaces: about
  // two voxels (the PSF and the threshold's staircase); joint_centres sets it from the mask's voxel size.
  double correlation_length_mm = 0.0;

  std::string validate() const;  // "" or what is wrong
};

struct SphereFitResult {
  CentreEstimate estimate;  // centre (mm LPS), covariance (mm^2) scaled by the residual variance
  double radius_mm = 0.0;
  double radius_sd_mm = 0.0;
  // RMS of the geometric residuals |p - c| - r over the points within 3 loss scales (mm), and over all.
  double rms_residual_mm = 0.0;
  double rms_residual_all_mm = 0.0;
  // Residual variance used to scale the covariance: sum of w_i r_i^2 / (sum w_i - 4), with w_i the robust
  // loss weight rho'(r_i^2) (1 for least squares).
  double residual_sd_mm = 0.0;
  double correlation_inflation = 1.0;  // factor applied to the covariance (1: points independent)
  int clusters = 0;                    // cells of correlation_length_mm in the cluster-robust covariance (0: not used)
  double cap_half_angle_deg = 0.0;     // angular extent of the patch seen from the centre
  int points_used = 0;                 // points given (all enter the robust fit)
  int inliers = 0;                     // within 3 loss scales
  int iterations = 0;
  double solve_ms = 0.0;  // wall time of the whole fit (start, solve, covariance)

  const glm::dvec3& centre() const { return estimate.centre; }
  bool identifiable() const { return estimate.identifiable; }
  nlohmann::json to_json() const;
};

// ConfigError on invalid options. Never throws for degenerate data: returns an unidentifiable result
// with the reason (call result.estimate.throw_if_unidentifiable() to make it an error).
SphereFitResult fit_sphere(const std::vector<glm::dvec3>& points, const SphereFitOptions& options = {});

// The closed-form algebraic (Kasa) sphere through the points: linear least squares on
// |p|^2 = 2 c.p + (r^2 - |c|^2). Returns false when the system is singular (coplanar points).
bool algebraic_sphere(const std::vector<glm::dvec3>& points, glm::dvec3& centre, double& radius_mm);

}  // namespace ivorybill::rig
