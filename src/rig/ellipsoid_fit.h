// Ball-joint centre from an egg-shaped articular surface (the humeral head is not a sphere, thesis
// 2.3.3): an ellipsoid fitted to the patch's points (mm, LPS) with Ceres.
//
// Model: centre c, semi-axes a (mm, > 0), rotation R (unit quaternion on ceres::EigenQuaternionManifold;
// the columns of R are the axis directions). The residual is the first-order geometric distance of a
// point to the surface, g / |grad g| with g(q) = |q / a| - 1 and q = R^T (p - c): exact for a sphere and to
// first order in the distance for any ellipsoid, so it has the units and noise of the scan (mm), unlike
// the algebraic residual |q/a|^2 - 1 that weighs points by where they lie on the surface. The exact
// orthogonal distance would need a polynomial root per point and evaluation; for the few-voxel noise of
// an isosurface the first-order distance differs from it by second-order terms.
// Start: the closed-form algebraic quadric through the points when it is an ellipsoid, else the sphere fit
// with the principal axes of the points as rotation.
//
// Identifiability: as for the sphere (too few points, collinear/coplanar, too small a cap, centre sd above
// the limit, rank-deficient covariance), plus a runaway shape: axis ratio above max_axis_ratio means the
// patch does not bound the ellipsoid. The rotation of a near-spheroid is not determined (two equal axes);
// that leaves the centre identifiable (the covariance is a pseudo-inverse over the determined directions)
// and is reported as rotation_identifiable == false.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "rig/centre_estimate.h"

namespace ivorybill::rig {

struct EllipsoidFitOptions {
  std::string joint = "joint";           // named in reasons and errors
  RobustLoss loss{};                     // Cauchy, 0.5 mm
  int min_points = 40;                   // 9 parameters
  double min_cap_half_angle_deg = 30.0;  // an ellipsoid needs more of its surface than a sphere
  double min_thickness_fraction = 0.01;  // smallest / largest principal sd of the points (coplanar below)
  double max_sd_mm = 5.0;                // centre sd (sd_mm) above this: not identifiable
  double max_axis_ratio = 4.0;           // largest / smallest semi-axis above this: runaway, not identifiable
  int max_iterations = 100;
  // Residuals of points closer than this are taken as correlated and the covariance is inflated by their
  // design effect (fit_support.h: correlation_inflation); 0: points independent. Voxel-mask surfaces: about
  // two voxels (the PSF and the threshold's staircase); joint_centres sets it from the mask's voxel size.
  double correlation_length_mm = 0.0;

  std::string validate() const;  // "" or what is wrong
};

struct EllipsoidFitResult {
  CentreEstimate estimate;       // centre (mm LPS), covariance (mm^2) scaled by the residual variance
  glm::dvec3 semi_axes_mm{0.0};  // descending
  glm::dvec3 semi_axes_sd_mm{0.0};
  glm::dmat3 axes{1.0};                // columns: unit directions (LPS) of the semi-axes, right-handed
  bool rotation_identifiable = false;  // false when two semi-axes agree within their sds
  double rms_residual_mm = 0.0;        // over points within 3 loss scales
  double rms_residual_all_mm = 0.0;
  double residual_sd_mm = 0.0;         // sqrt(sum w r^2 / (sum w - 9)), scales the covariance
  double correlation_inflation = 1.0;  // factor applied to the covariance (1: points independent)
  int clusters = 0;                    // cells of correlation_length_mm in the cluster-robust covariance (0: not used)
  double cap_half_angle_deg = 0.0;     // angular extent of the patch seen from the centre
  bool algebraic_start = false;        // the start was the algebraic ellipsoid (else the sphere fit)
  int points_used = 0;
  int inliers = 0;
  int iterations = 0;
  double solve_ms = 0.0;

  const glm::dvec3& centre() const { return estimate.centre; }
  bool identifiable() const { return estimate.identifiable; }
  nlohmann::json to_json() const;
};

// ConfigError on invalid options; degenerate data give an unidentifiable result with its reason.
EllipsoidFitResult fit_ellipsoid(const std::vector<glm::dvec3>& points, const EllipsoidFitOptions& options = {});

}  // namespace ivorybill::rig
