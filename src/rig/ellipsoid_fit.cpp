#include "rig/ellipsoid_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "core/error.h"
#include "rig/fit_support.h"
#include "rig/sphere_fit.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
using namespace detail;

// First-order geometric distance to the ellipsoid (see the header): with q = R^T (p - c), u = q / a,
// g = |u| - 1 and grad g = (q / a^2) / |u|, so g / |grad g| = (|u| - 1) |u| / |q / a^2|.
struct EllipsoidResidual {
  dvec3 p;
  template <class T>
  bool operator()(const T* c, const T* a, const T* quat, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rot(quat);  // x, y, z, w (EigenQuaternionManifold)
    const Eigen::Matrix<T, 3, 1> d(T(p.x) - c[0], T(p.y) - c[1], T(p.z) - c[2]);
    const Eigen::Matrix<T, 3, 1> q = rot.conjugate() * d;
    const Eigen::Matrix<T, 3, 1> u(q(0) / a[0], q(1) / a[1], q(2) / a[2]);
    const Eigen::Matrix<T, 3, 1> v(u(0) / a[0], u(1) / a[1], u(2) / a[2]);
    const T nu = u.norm();
    residual[0] = (nu - T(1.0)) * nu / v.norm();
    return true;
  }
};

double residual_of(const dvec3& p, const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Quaterniond& rot) {
  const Eigen::Vector3d q = rot.conjugate() * (to_eigen(p) - c);
  const Eigen::Vector3d u = q.cwiseQuotient(a), v = u.cwiseQuotient(a);
  return (u.norm() - 1.0) * u.norm() / v.norm();
}

// Algebraic quadric x^T M x + 2 b.x = 1 (centred coordinates) by linear least squares; an ellipsoid when
// M / k is positive definite with k = 1 + x0^T M x0, x0 = -M^-1 b.
bool algebraic_ellipsoid(const std::vector<dvec3>& points, const Eigen::Vector3d& mean, Eigen::Vector3d& centre,
                         Eigen::Vector3d& semi_axes, Eigen::Matrix3d& axes) {
  Eigen::MatrixXd d(points.size(), 9);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d x = to_eigen(points[i]) - mean;
    d.row(static_cast<Eigen::Index>(i)) << x(0) * x(0), x(1) * x(1), x(2) * x(2), 2 * x(0) * x(1), 2 * x(0) * x(2),
        2 * x(1) * x(2), 2 * x(0), 2 * x(1), 2 * x(2);
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(d);
  if (qr.rank() < 9) return false;
  const Eigen::VectorXd s = qr.solve(Eigen::VectorXd::Ones(static_cast<Eigen::Index>(points.size())));
  Eigen::Matrix3d m;
  m << s(0), s(3), s(4), s(3), s(1), s(5), s(4), s(5), s(2);
  const Eigen::Vector3d b(s(6), s(7), s(8));
  if (std::abs(m.determinant()) < 1e-300) return false;
  const Eigen::Vector3d x0 = -m.inverse() * b;
  const double k = 1.0 + x0.dot(m * x0);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m / k);
  if (!(eig.eigenvalues()(0) > 0.0)) return false;
  centre = x0 + mean;
  semi_axes = eig.eigenvalues().cwiseInverse().cwiseSqrt();
  axes = eig.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  return semi_axes.allFinite();
}

}  // namespace

std::string EllipsoidFitOptions::validate() const {
  if (const std::string e = loss.validate(); !e.empty()) return e;
  if (min_points < 10) return fmt::format("min_points {} must be >= 10 (an ellipsoid has 9 parameters)", min_points);
  if (!(min_cap_half_angle_deg >= 0.0 && min_cap_half_angle_deg < 180.0))
    return fmt::format("min_cap_half_angle_deg {} must be in [0, 180)", min_cap_half_angle_deg);
  if (!(min_thickness_fraction >= 0.0 && min_thickness_fraction < 1.0))
    return fmt::format("min_thickness_fraction {} must be in [0, 1)", min_thickness_fraction);
  if (!(max_sd_mm > 0.0)) return fmt::format("max_sd_mm {} must be > 0", max_sd_mm);
  if (!(max_axis_ratio > 1.0)) return fmt::format("max_axis_ratio {} must be > 1", max_axis_ratio);
  if (max_iterations < 1) return fmt::format("max_iterations {} must be >= 1", max_iterations);
  if (!(correlation_length_mm >= 0.0) || !std::isfinite(correlation_length_mm))
    return fmt::format("correlation_length_mm {} must be a finite number >= 0", correlation_length_mm);
  return "";
}

nlohmann::json EllipsoidFitResult::to_json() const {
  nlohmann::json ax = nlohmann::json::array();
  for (int k = 0; k < 3; ++k) ax.push_back({axes[k].x, axes[k].y, axes[k].z});
  return {{"estimate", estimate.to_json()},
          {"semi_axes_mm", {semi_axes_mm.x, semi_axes_mm.y, semi_axes_mm.z}},
          {"semi_axes_sd_mm", {semi_axes_sd_mm.x, semi_axes_sd_mm.y, semi_axes_sd_mm.z}},
          {"axes", ax},
          {"rotation_identifiable", rotation_identifiable},
          {"rms_residual_mm", rms_residual_mm},
          {"rms_residual_all_mm", rms_residual_all_mm},
          {"residual_sd_mm", residual_sd_mm},
          {"correlation_inflation", correlation_inflation},
          {"clusters", clusters},
          {"cap_half_angle_deg", cap_half_angle_deg},
          {"algebraic_start", algebraic_start},
          {"points_used", points_used},
          {"inliers", inliers},
          {"iterations", iterations},
          {"solve_ms", solve_ms}};
}

EllipsoidFitResult fit_ellipsoid(const std::vector<dvec3>& points, const EllipsoidFitOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("ellipsoid fit: " + e);
  const Stopwatch clock;
  EllipsoidFitResult r;
  r.estimate.joint = options.joint;
  r.estimate.method = "ellipsoid";
  r.points_used = static_cast<int>(points.size());
  auto fail = [&](std::string why) {
    r.estimate.identifiable = false;
    r.estimate.reason = std::move(why);
    r.solve_ms = clock.ms();
    return r;
  };
  PrincipalAxes pa;
  if (std::string why =
          point_patch_problem(points, options.min_points, options.min_thickness_fraction, true, "ellipsoid", pa);
      !why.empty())
    return fail(std::move(why));
  const Eigen::Vector3d sd = pa.variances.cwiseSqrt();

  // Start.
  Eigen::Vector3d c0, a0;
  Eigen::Matrix3d r0;
  r.algebraic_start =
      algebraic_ellipsoid(points, pa.mean, c0, a0, r0) && a0.maxCoeff() <= options.max_axis_ratio * a0.minCoeff();
  if (!r.algebraic_start) {
    SphereFitOptions so;
    so.joint = options.joint;
    so.loss = options.loss;
    so.min_points = 5;
    so.min_cap_half_angle_deg = 0.0;
    so.max_sd_mm = 1e300;
    const SphereFitResult s = fit_sphere(points, so);
    if (s.estimate.reason.rfind("the Ceres", 0) == 0 || !(s.radius_mm > 0.0))
      return fail("no start: the sphere fit failed: " + s.estimate.reason);
    c0 = to_eigen(s.centre());
    a0 = Eigen::Vector3d::Constant(s.radius_mm);
    r0 = pa.axes;
    if (r0.determinant() < 0) r0.col(2) = -r0.col(2);
  }

  const Eigen::Vector3d& mean = pa.mean;
  Eigen::Vector3d cc = c0 - mean;
  double c[3] = {cc(0), cc(1), cc(2)}, a[3] = {a0(0), a0(1), a0(2)};
  const Eigen::Quaterniond q0(r0);
  double quat[4] = {q0.x(), q0.y(), q0.z(), q0.w()};
  ceres::Problem problem;
  for (const auto& p : points)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<EllipsoidResidual, 1, 3, 3, 4>(new EllipsoidResidual{p - to_glm(mean)}),
        make_loss(options.loss), c, a, quat);
  problem.SetManifold(quat, new ceres::EigenQuaternionManifold());
  const double a_min = 1e-3 * sd(2);
  for (int k = 0; k < 3; ++k) problem.SetParameterLowerBound(a, k, a_min);
  const ceres::Solver::Options so = small_problem_options(options.max_iterations);  // 9 unknowns
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  r.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) return fail("the Ceres solve failed: " + summary.message);

  const Eigen::Vector3d centre = Eigen::Vector3d(c[0], c[1], c[2]) + mean, axes_len(a[0], a[1], a[2]);
  const Eigen::Quaterniond rot = Eigen::Quaterniond(quat[3], quat[0], quat[1], quat[2]).normalized();
  r.estimate.centre = to_glm(centre);
  double sum2 = 0.0, in2 = 0.0, wsum = 0.0, wr2 = 0.0;
  std::vector<double> res, wts;
  res.reserve(points.size()), wts.reserve(points.size());
  for (const auto& p : points) {
    const double e = residual_of(p, centre, axes_len, rot);
    res.push_back(e), wts.push_back(loss_weight(options.loss, e));
    sum2 += e * e;
    if (options.loss.kind == LossKind::none || std::abs(e) <= 3.0 * options.loss.scale_mm) in2 += e * e, ++r.inliers;
    const double w = loss_weight(options.loss, e);
    wsum += w, wr2 += w * e * e;
  }
  r.rms_residual_all_mm = std::sqrt(sum2 / static_cast<double>(points.size()));
  r.rms_residual_mm = r.inliers ? std::sqrt(in2 / r.inliers) : 0.0;
  r.residual_sd_mm = std::sqrt(wsum > 9.0 ? wr2 / (wsum - 9.0) : 0.0);
  r.correlation_inflation = correlation_inflation(points, res, wts, options.correlation_length_mm);
  const double variance = r.residual_sd_mm * r.residual_sd_mm * r.correlation_inflation;
  r.cap_half_angle_deg = cap_half_angle_deg(points, r.estimate.centre);

  // Canonical order: semi-axes descending, right-handed axes.
  const Eigen::Matrix3d rm = rot.toRotationMatrix();
  std::array<int, 3> order = {0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int i, int j) { return axes_len(i) > axes_len(j); });
  Eigen::Matrix3d axes_sorted;
  for (int k = 0; k < 3; ++k) axes_sorted.col(k) = rm.col(order[k]);
  if (axes_sorted.determinant() < 0) axes_sorted.col(2) = -axes_sorted.col(2);
  r.semi_axes_mm = dvec3(axes_len(order[0]), axes_len(order[1]), axes_len(order[2]));
  r.axes = to_glm_mat(axes_sorted);

  // Covariance: pseudo-inverse over the determined directions (a near-spheroid leaves a rotation free,
  // which does not move the centre), scaled by the weighted residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-12;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {{c, c}, {a, a}};
  if (!covariance.Compute(blocks, &problem))
    return fail("the fit's Jacobian is rank-deficient: the patch does not determine a centre");
  double ccov[9], acov[9];
  covariance.GetCovarianceBlock(c, c, ccov);
  covariance.GetCovarianceBlock(a, a, acov);
  r.estimate.covariance = variance * from_row_major(ccov);
  if (Eigen::MatrixXd v; cluster_robust_covariance(problem, {c, a, quat}, points, 1, options.correlation_length_mm,
                                                   kMinClusters, 0, 3, v, r.clusters))
    r.estimate.covariance = to_glm_mat(Eigen::Matrix3d(covariance_max(to_eigen(r.estimate.covariance), v)));
  for (int k = 0; k < 3; ++k) r.semi_axes_sd_mm[k] = std::sqrt(std::max(0.0, variance * acov[4 * order[k]]));
  // Rotation determined when each pair of semi-axes differs by more than 3 combined sds.
  r.rotation_identifiable = true;
  for (int k = 0; k < 2; ++k)
    if (r.semi_axes_mm[k] - r.semi_axes_mm[k + 1] < 3.0 * std::hypot(r.semi_axes_sd_mm[k], r.semi_axes_sd_mm[k + 1]))
      r.rotation_identifiable = false;
  r.solve_ms = clock.ms();

  if (r.cap_half_angle_deg < options.min_cap_half_angle_deg)
    return fail(
        fmt::format("the patch covers a cap of half-angle {:.1f} deg, at least {:.1f} deg needed for an "
                    "ellipsoid: too flat to define a centre",
                    r.cap_half_angle_deg, options.min_cap_half_angle_deg));
  if (r.semi_axes_mm.x > options.max_axis_ratio * r.semi_axes_mm.z)
    return fail(
        fmt::format("the fitted semi-axes {:.3g}, {:.3g}, {:.3g} mm have a ratio above {:.3g}: the patch does "
                    "not bound the ellipsoid",
                    r.semi_axes_mm.x, r.semi_axes_mm.y, r.semi_axes_mm.z, options.max_axis_ratio));
  const double s = r.estimate.sd_mm();
  if (!(s <= options.max_sd_mm))
    return fail(fmt::format("the centre's sd {:.3g} mm exceeds the limit {:.3g} mm (patch too flat or too noisy)", s,
                            options.max_sd_mm));
  r.estimate.identifiable = true;
  r.estimate.reason.clear();
  return r;
}

}  // namespace ivorybill::rig
