// Hinge-joint axes (elbow, wrist) from the condyle surfaces (mm, LPS): a cylinder (or a circle, for a
// ring of points) fitted with Ceres; the axis direction lives on ceres::SphereManifold<3>.
//
// Models and residuals (geometric distances, mm, not algebraic ones, so that each residual is the
// scan's surface error and the covariance's scale is the isosurface noise):
// - cylinder: |(p - x0) x d| - r, the distance of the point from the axis line (x0, d) minus the radius.
//   x0 moves only in the plane through the start point perpendicular to the start axis (2 parameters):
//   sliding along the axis changes nothing, so that gauge is removed rather than left rank-deficient.
// - circle: the distance to a circle of centre c, normal n and radius r, as two residuals: the height
//   n.(p - c) above its plane and the in-plane radial error |(p - c) - (n.(p - c)) n| - r (their squares
//   sum to the squared distance to the circle curve).
// Start: each principal axis of the points (or the caller's axis_hint) as the axis, with the algebraic
// (Kasa) circle of the points projected onto the perpendicular plane; the start whose projection is most
// circular is refined (the next ones only if that refinement fails).
//
// Identifiability: fewer than min_points points, collinear points, an arc of less than min_arc_deg
// around the axis (a nearly flat strip defines no axis), a cylinder patch shorter along the axis than
// min_axial_extent_fraction of its radius (a ring), an axis or point sd above the limits (a ring of
// points defines no cylinder axis: use the circle model), or a rank-deficient covariance → unidentifiable,
// with the reason.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "rig/centre_estimate.h"

namespace ivorybill::rig {

enum class HingeModel { cylinder, circle };
std::string to_string(HingeModel model);
HingeModel hinge_model_from_string(const std::string& s);  // "cylinder" | "circle"; ConfigError otherwise

struct HingeFitOptions {
  std::string joint = "joint";  // named in reasons and errors
  HingeModel model = HingeModel::cylinder;
  RobustLoss loss{};          // Cauchy, 0.5 mm
  glm::dvec3 axis_hint{0.0};  // start direction (any length); zero: try the points' principal axes
  int min_points = 20;
  double min_arc_deg = 45.0;               // angular span of the points around the axis
  double max_axis_sd_deg = 10.0;           // axis direction sd above this: not identifiable
  double min_axial_extent_fraction = 0.5;  // cylinder: axial extent (5-95 %) / radius below this is a ring
  double max_point_sd_mm = 5.0;            // axis point (circle centre) sd above this: not identifiable
  double min_thickness_fraction = 0.01;    // collinear below (second / largest principal sd)
  int max_iterations = 100;
  // Residuals of points closer than this are taken as correlated and the covariance is inflated by their
  // design effect (fit_support.h: correlation_inflation); 0: points independent. Voxel-mask surfaces: about
  // two voxels (the PSF and the threshold's staircase); joint_centres sets it from the mask's voxel size.
  double correlation_length_mm = 0.0;

  std::string validate() const;  // "" or what is wrong
};

struct HingeFitResult {
  std::string joint;
  HingeModel model = HingeModel::cylinder;
  bool identifiable = false;
  std::string reason;              // why not ("" when identifiable)
  glm::dvec3 axis{0.0, 0.0, 1.0};  // unit direction (LPS); sign: its largest-magnitude component > 0
  // cylinder: where the axis crosses the plane through the start point perpendicular to the start axis
  // (near the points' centroid); circle: the circle's centre.
  glm::dvec3 point{0.0};  // mm LPS
  double radius_mm = 0.0;
  double radius_sd_mm = 0.0;
  glm::dmat3 axis_covariance{0.0};   // ambient covariance of the unit axis (rad^2, rank 2)
  glm::dmat3 point_covariance{0.0};  // mm^2 (cylinder: rank 2, nothing along the axis)
  double axis_sd_deg = 0.0;          // sqrt of the largest eigenvalue of axis_covariance, degrees
  double point_sd_mm = 0.0;          // sqrt of the largest eigenvalue of point_covariance
  double rms_residual_mm = 0.0;      // over points within 3 loss scales
  double rms_residual_all_mm = 0.0;
  double residual_sd_mm = 0.0;         // scales the covariances
  double correlation_inflation = 1.0;  // factor applied to the covariance (1: points independent)
  int clusters = 0;                    // cells of correlation_length_mm in the cluster-robust covariance (0: not used)
  double arc_deg = 0.0;                // angular span of the points around the axis (360 - largest gap)
  double axial_extent_mm = 0.0;        // 5th-95th percentile extent of the points along the axis
  int points_used = 0;
  int inliers = 0;
  int iterations = 0;
  double solve_ms = 0.0;

  // The circle centre as a centre estimate (circle model); for a cylinder the along-axis variance is
  // unidentified_variance_mm2 and the estimate is marked unidentifiable (a line, not a point).
  CentreEstimate centre_estimate() const;
  void throw_if_unidentifiable() const;  // SolverError("<joint>: hinge axis not identifiable: ...")
  nlohmann::json to_json() const;
};

// ConfigError on invalid options; degenerate data give an unidentifiable result with its reason.
HingeFitResult fit_hinge(const std::vector<glm::dvec3>& points, const HingeFitOptions& options = {});

}  // namespace ivorybill::rig
