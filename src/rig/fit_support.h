// Private helpers of the src/rig fits (included by .cpp files only, so Ceres and Eigen stay out of the
// public headers): glm <-> Eigen, principal axes, robust-loss objects, covariance blocks and timing.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <glm/glm.hpp>

#include "rig/centre_estimate.h"

namespace ivorybill::rig::detail {

constexpr double pi = 3.14159265358979323846;
inline double deg(double rad) { return rad * 180.0 / pi; }
inline double rad(double deg) { return deg * pi / 180.0; }

inline Eigen::Vector3d to_eigen(const glm::dvec3& v) { return {v.x, v.y, v.z}; }
inline glm::dvec3 to_glm(const Eigen::Vector3d& v) { return {v(0), v(1), v(2)}; }
inline Eigen::Matrix3d to_eigen(const glm::dmat3& m) {
  Eigen::Matrix3d e;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) e(i, j) = m[j][i];
  return e;
}
inline glm::dmat3 to_glm_mat(const Eigen::Matrix3d& e) {
  glm::dmat3 m(0.0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[j][i] = e(i, j);
  return m;
}

// Principal axes of a point set: mean, and eigenvalues (ascending variances, mm^2) with their vectors.
struct PrincipalAxes {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d variances = Eigen::Vector3d::Zero();  // ascending
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();   // columns, matching variances
};
PrincipalAxes principal_axes(const std::vector<glm::dvec3>& points);

// Why a point patch cannot define a fit, or "" when it can: a point that is not finite, fewer than
// min_points, all points coincident, collinear (the middle principal sd below min_thickness_fraction of the
// largest) and, for surfaces that need depth (spheres, ellipsoids; not a hinge's cylinder), coplanar.
// `fit` names the fit in the message ("sphere"); `axes` receives the principal axes of the patch.
std::string point_patch_problem(const std::vector<glm::dvec3>& points, int min_points, double min_thickness_fraction,
                                bool needs_depth, const char* fit, PrincipalAxes& axes);

// Angular extent of the points seen from the centre: the 95th percentile of the angle between each
// point's direction and their mean direction (180 deg when the directions cancel: a closed surface). Degrees.
double cap_half_angle_deg(const std::vector<glm::dvec3>& points, const glm::dvec3& centre);

// A new loss object for Ceres (nullptr for LossKind::none); the caller's Problem takes ownership.
ceres::LossFunction* make_loss(const RobustLoss& loss);
// rho'(s) at s = r^2 for the loss: the weight of a residual in the normal equations.
double loss_weight(const RobustLoss& loss, double r);

// 3x3 row-major block -> glm (column-major) and back.
glm::dmat3 from_row_major(const double* a);

// Symmetric 3x3: eigenvalues ascending.
Eigen::Vector3d eigenvalues(const glm::dmat3& m);

// Kish's design effect of spatially correlated residuals: the factor by which the variance of a least-squares
// estimate exceeds the one computed as if the residuals were independent. Surface points from a voxel mask are
// not independent samples: the scanner's blur (PSF sigma ~0.5 voxel, support ~ +-1.5 voxels) and the threshold's
// staircase move the points of one voxel neighbourhood together (a voxel's in/out decision shifts up to six face
// points at once). With u_i = sqrt(w_i) r_i (residual r_i, robust weight w_i), the variance of sum_i u_i x_i is
// sum_i sum_j u_i u_j x_i x_j; taking the covariance of u_i and u_j as their product for pairs closer than
// `radius_mm` and zero beyond gives k = sum_i sum_{|p_i - p_j| <= radius} u_i u_j / sum_i u_i^2 (i = j included),
// clamped to [1, n]. radius_mm <= 0 or fewer than two points: 1 (independent points). The fit's residuals are
// orthogonal to its Jacobian, which removes part of the correlation at the scale of the whole patch; k is thus
// a lower bound of the inflation, exact for correlation lengths well below the patch size.
double correlation_inflation(const std::vector<glm::dvec3>& points, const std::vector<double>& residuals,
                             const std::vector<double>& weights, double radius_mm);

// Cluster-robust ("sandwich") covariance of a least-squares fit whose residual blocks are one per point, in
// the order of `points` (rows_per_point rows each): the points are grouped in cubic cells of cluster_mm, and
//   V = A^+ (sum_g s_g s_g^T) A^+ * G/(G-1) * (N-1)/(N-p),   A = J^T J,  s_g = sum_{rows of cell g} J_i^T r_i,
// with J and r as Ceres evaluates them (robust loss applied), G cells, N rows, p tangent parameters. Unlike
// sigma^2 A^-1 it assumes neither independent points nor a model that fits: errors shared by the points of a
// cell and a misfit that varies over the patch (a mask's staircase, a bone that is no exact sphere) show up
// in the spread of the cells' scores. Returns false (and leaves `out` alone) when fewer than min_clusters
// cells hold points or the evaluation fails. `out` receives the block of columns [first, first + size).
bool cluster_robust_covariance(ceres::Problem& problem, const std::vector<double*>& parameter_blocks,
                               const std::vector<glm::dvec3>& points, int rows_per_point, double cluster_mm,
                               int min_clusters, int first, int size, Eigen::MatrixXd& out, int& clusters);

// Fewer cells than this make the cluster-robust covariance too noisy to use (it has G - 1 degrees of freedom).
inline constexpr int kMinClusters = 6;

// The per-direction maximum of two covariances (symmetric positive semi-definite, `a` positive definite):
// a^(1/2) max(I, a^(-1/2) b a^(-1/2)) a^(1/2), never smaller than either in any direction.

Eigen::MatrixXd covariance_max(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

// Ceres settings for the fits' small problems (a handful of unknowns, thousands of residual rows): dense normal
// equations, silent, one thread (the callers run in parallel themselves).
inline ceres::Solver::Options small_problem_options(int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.logging_type = ceres::SILENT;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  return so;
}

class Stopwatch {
 public:
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace ivorybill::rig::detail
