#include "rig/sphere_fit.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "core/error.h"
#include "rig/fit_support.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
using namespace detail;

// Orthogonal distance of a point to the sphere (c, r). Geometric rather than algebraic: the algebraic
// residual |p-c|^2 - r^2 = (|p-c| - r)(|p-c| + r) scales each point's error by its distance from the
// centre, so on a partial cap it biases the centre toward the patch and misstates the noise; the
// geometric one is the surface-normal error of the scan, whose sd is the isosurface noise in mm.
struct SphereResidual {
  dvec3 p;
  template <class T>
  bool operator()(const T* c, const T* r, T* residual) const {
    const T dx = T(p.x) - c[0], dy = T(p.y) - c[1], dz = T(p.z) - c[2];
    residual[0] = ceres::sqrt(dx * dx + dy * dy + dz * dz) - r[0];
    return true;
  }
};

}  // namespace

std::string SphereFitOptions::validate() const {
  if (const std::string e = loss.validate(); !e.empty()) return e;
  if (min_points < 5) return fmt::format("min_points {} must be >= 5 (a sphere has 4 parameters)", min_points);
  if (!(min_cap_half_angle_deg >= 0.0 && min_cap_half_angle_deg < 180.0))
    return fmt::format("min_cap_half_angle_deg {} must be in [0, 180)", min_cap_half_angle_deg);
  if (!(min_thickness_fraction >= 0.0 && min_thickness_fraction < 1.0))
    return fmt::format("min_thickness_fraction {} must be in [0, 1)", min_thickness_fraction);
  if (!(max_sd_mm > 0.0)) return fmt::format("max_sd_mm {} must be > 0", max_sd_mm);
  if (max_iterations < 1) return fmt::format("max_iterations {} must be >= 1", max_iterations);
  if (!(correlation_length_mm >= 0.0) || !std::isfinite(correlation_length_mm))
    return fmt::format("correlation_length_mm {} must be a finite number >= 0", correlation_length_mm);
  return "";
}

nlohmann::json SphereFitResult::to_json() const {
  return {{"estimate", estimate.to_json()},
          {"radius_mm", radius_mm},
          {"radius_sd_mm", radius_sd_mm},
          {"rms_residual_mm", rms_residual_mm},
          {"rms_residual_all_mm", rms_residual_all_mm},
          {"residual_sd_mm", residual_sd_mm},
          {"correlation_inflation", correlation_inflation},
          {"clusters", clusters},
          {"cap_half_angle_deg", cap_half_angle_deg},
          {"points_used", points_used},
          {"inliers", inliers},
          {"iterations", iterations},
          {"solve_ms", solve_ms}};
}

bool algebraic_sphere(const std::vector<dvec3>& points, dvec3& centre, double& radius_mm) {
  if (points.size() < 4) return false;
  const PrincipalAxes pa = principal_axes(points);
  // Centred coordinates keep the normal equations well conditioned far from the origin.
  Eigen::MatrixXd a(points.size(), 4);
  Eigen::VectorXd b(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d q = to_eigen(points[i]) - pa.mean;
    a.row(static_cast<Eigen::Index>(i)) << 2.0 * q(0), 2.0 * q(1), 2.0 * q(2), 1.0;
    b(static_cast<Eigen::Index>(i)) = q.squaredNorm();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 4) return false;
  const Eigen::Vector4d x = qr.solve(b);
  const Eigen::Vector3d c = x.head<3>();
  const double r2 = x(3) + c.squaredNorm();
  if (!(r2 > 0.0) || !std::isfinite(r2)) return false;
  centre = to_glm(Eigen::Vector3d(c + pa.mean));
  radius_mm = std::sqrt(r2);
  return true;
}

SphereFitResult fit_sphere(const std::vector<dvec3>& points, const SphereFitOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("sphere fit: " + e);
  const Stopwatch clock;
  SphereFitResult r;
  r.estimate.joint = options.joint;
  r.estimate.method = "sphere";
  r.points_used = static_cast<int>(points.size());
  auto fail = [&](std::string why) {
    r.estimate.identifiable = false;
    r.estimate.reason = std::move(why);
    r.solve_ms = clock.ms();
    return r;
  };
  PrincipalAxes pa;
  if (std::string why =
          point_patch_problem(points, options.min_points, options.min_thickness_fraction, true, "sphere", pa);
      !why.empty())
    return fail(std::move(why));

  dvec3 c0;
  double r0 = 0.0;
  if (!algebraic_sphere(points, c0, r0)) return fail("the algebraic sphere fit is singular (coplanar points)");

  // Solve in coordinates centred on the point mean (conditioning), then shift back.
  const dvec3 mean = to_glm(pa.mean);
  double c[3] = {c0.x - mean.x, c0.y - mean.y, c0.z - mean.z}, rad[1] = {r0};
  ceres::Problem problem;
  for (const auto& p : points)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SphereResidual, 1, 3, 1>(new SphereResidual{p - mean}),
                             make_loss(options.loss), c, rad);
  problem.SetParameterLowerBound(rad, 0, 0.0);
  const ceres::Solver::Options so = small_problem_options(options.max_iterations);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  r.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) return fail("the Ceres solve failed: " + summary.message);

  const dvec3 centre = dvec3(c[0], c[1], c[2]) + mean;
  r.estimate.centre = centre;
  r.radius_mm = rad[0];
  double sum2 = 0.0, in2 = 0.0, wsum = 0.0, wr2 = 0.0;
  std::vector<double> res, wts;
  res.reserve(points.size()), wts.reserve(points.size());
  for (const auto& p : points) {
    const double e = glm::length(p - centre) - r.radius_mm;
    res.push_back(e), wts.push_back(loss_weight(options.loss, e));
    sum2 += e * e;
    if (options.loss.kind == LossKind::none || std::abs(e) <= 3.0 * options.loss.scale_mm) in2 += e * e, ++r.inliers;
    const double w = loss_weight(options.loss, e);
    wsum += w, wr2 += w * e * e;
  }
  r.rms_residual_all_mm = std::sqrt(sum2 / static_cast<double>(points.size()));
  r.rms_residual_mm = r.inliers ? std::sqrt(in2 / r.inliers) : 0.0;
  r.residual_sd_mm = std::sqrt(wsum > 4.0 ? wr2 / (wsum - 4.0) : 0.0);
  r.correlation_inflation = correlation_inflation(points, res, wts, options.correlation_length_mm);
  const double variance = r.residual_sd_mm * r.residual_sd_mm * r.correlation_inflation;
  r.cap_half_angle_deg = cap_half_angle_deg(points, centre);

  // Covariance of the centre: (J^T J)^-1 of the robustified problem (Ceres applies the loss), scaled by
  // the weighted residual variance, since the residuals' sd is unknown a priori.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = 0;  // rank deficiency is an unidentifiable fit, not something to project away
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {{c, c}, {rad, rad}};
  if (!covariance.Compute(blocks, &problem))
    return fail("the fit's Jacobian is rank-deficient: the patch does not determine a centre");
  double cc[9], rr[1];
  covariance.GetCovarianceBlock(c, c, cc);
  covariance.GetCovarianceBlock(rad, rad, rr);
  r.estimate.covariance = variance * from_row_major(cc);
  // The covariance is never below the cluster-robust one in any direction (fit_support.h): the points of a
  // voxel mask share errors over a few voxels, and a head is no exact sphere.
  if (Eigen::MatrixXd v; cluster_robust_covariance(problem, {c, rad}, points, 1, options.correlation_length_mm,
                                                   kMinClusters, 0, 3, v, r.clusters))
    r.estimate.covariance = to_glm_mat(Eigen::Matrix3d(covariance_max(to_eigen(r.estimate.covariance), v)));
  r.radius_sd_mm = std::sqrt(std::max(0.0, variance * rr[0]));
  r.solve_ms = clock.ms();

  if (r.cap_half_angle_deg < options.min_cap_half_angle_deg)
    return fail(
        fmt::format("the patch covers a cap of half-angle {:.1f} deg (radius {:.2f} mm), at least {:.1f} deg "
                    "needed: too flat to define a centre",
                    r.cap_half_angle_deg, r.radius_mm, options.min_cap_half_angle_deg));
  const double s = r.estimate.sd_mm();
  if (!(s <= options.max_sd_mm))
    return fail(fmt::format("the centre's sd {:.3g} mm exceeds the limit {:.3g} mm (patch too flat or too noisy)", s,
                            options.max_sd_mm));
  r.estimate.identifiable = true;
  r.estimate.reason.clear();
  return r;
}

}  // namespace ivorybill::rig
