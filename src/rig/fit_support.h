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

// A new loss object for Ceres (nullptr for LossKind::none); the caller's Problem takes ownership.
ceres::LossFunction* make_loss(const RobustLoss& loss);
// rho'(s) at s = r^2 for the loss: the weight of a residual in the normal equations.
double loss_weight(const RobustLoss& loss, double r);

// 3x3 row-major block -> glm (column-major) and back.
glm::dmat3 from_row_major(const double* a);

// Symmetric 3x3: eigenvalues ascending.
Eigen::Vector3d eigenvalues(const glm::dmat3& m);

class Stopwatch {
 public:
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace ivorybill::rig::detail
