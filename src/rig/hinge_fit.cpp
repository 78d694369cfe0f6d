#include "rig/hinge_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "core/error.h"
#include "rig/fit_support.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
using namespace detail;

// Distance of the point from the axis line minus the radius (see the header). x0 = o + u e1 + v e2.
struct CylinderResidual {
  dvec3 p, o, e1, e2;
  template <class T>
  bool operator()(const T* d, const T* uv, const T* r, T* residual) const {
    const T x = T(p.x) - (T(o.x) + uv[0] * e1.x + uv[1] * e2.x);
    const T y = T(p.y) - (T(o.y) + uv[0] * e1.y + uv[1] * e2.y);
    const T z = T(p.z) - (T(o.z) + uv[0] * e1.z + uv[1] * e2.z);
    const T cx = y * d[2] - z * d[1], cy = z * d[0] - x * d[2], cz = x * d[1] - y * d[0];
    residual[0] = ceres::sqrt(cx * cx + cy * cy + cz * cz) - r[0];
    return true;
  }
};

// Height above the circle's plane and in-plane radial error (see the header).
struct CircleResidual {
  dvec3 p;
  template <class T>
  bool operator()(const T* c, const T* n, const T* r, T* residual) const {
    const T x = T(p.x) - c[0], y = T(p.y) - c[1], z = T(p.z) - c[2];
    const T h = n[0] * x + n[1] * y + n[2] * z;
    const T ix = x - h * n[0], iy = y - h * n[1], iz = z - h * n[2];
    residual[0] = h;
    residual[1] = ceres::sqrt(ix * ix + iy * iy + iz * iz) - r[0];
    return true;
  }
};

void perpendicular_basis(const dvec3& d, dvec3& e1, dvec3& e2) {
  e1 = glm::normalize(glm::cross(d, std::abs(d.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0)));
  e2 = glm::cross(d, e1);
}

// Algebraic (Kasa) circle through 2-D points: |q|^2 = 2 c.q + (r^2 - |c|^2).
bool algebraic_circle(const std::vector<Eigen::Vector2d>& q, Eigen::Vector2d& c, double& r) {
  Eigen::MatrixXd a(q.size(), 3);
  Eigen::VectorXd b(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    a.row(static_cast<Eigen::Index>(i)) << 2 * q[i](0), 2 * q[i](1), 1.0;
    b(static_cast<Eigen::Index>(i)) = q[i].squaredNorm();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 3) return false;
  const Eigen::Vector3d x = qr.solve(b);
  c = x.head<2>();
  const double r2 = x(2) + c.squaredNorm();
  if (!(r2 > 0.0) || !std::isfinite(r2)) return false;
  r = std::sqrt(r2);
  return true;
}

dvec3 canonical_sign(dvec3 d) {
  const dvec3 a = glm::abs(d);
  const int k = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
  return d[k] < 0.0 ? -d : d;
}

double largest_sd(const glm::dmat3& cov) { return std::sqrt(std::max(0.0, eigenvalues(cov)(2))); }

// Angular span of the points around the axis (360 - the largest gap between sorted angles), and the
// 5-95 % extent along it.
void coverage(const std::vector<dvec3>& points, const dvec3& x0, const dvec3& d, double& arc_deg, double& extent) {
  dvec3 e1, e2;
  perpendicular_basis(d, e1, e2);
  std::vector<double> ang, ax;
  for (const auto& p : points) {
    const dvec3 v = p - x0;
    ang.push_back(std::atan2(glm::dot(v, e2), glm::dot(v, e1)));
    ax.push_back(glm::dot(v, d));
  }
  std::sort(ang.begin(), ang.end());
  double gap = ang.front() + 2 * pi - ang.back();
  for (std::size_t i = 1; i < ang.size(); ++i) gap = std::max(gap, ang[i] - ang[i - 1]);
  arc_deg = deg(2 * pi - gap);
  std::sort(ax.begin(), ax.end());
  const auto at = [&](double f) { return ax[std::min(ax.size() - 1, static_cast<std::size_t>(f * ax.size()))]; };
  extent = at(0.95) - at(0.05);
}

// The axes to start from: the caller's hint, else the points' principal axes (the circle: the normal
// of their plane only).
std::vector<dvec3> start_axes(const HingeFitOptions& options, const PrincipalAxes& pa) {
  std::vector<dvec3> starts;
  if (glm::length(options.axis_hint) > 0.0)
    starts.push_back(glm::normalize(options.axis_hint));
  else if (options.model == HingeModel::circle)
    starts.push_back(to_glm(Eigen::Vector3d(pa.axes.col(0))));
  else
    for (int k = 0; k < 3; ++k) starts.push_back(to_glm(Eigen::Vector3d(pa.axes.col(k))));
  return starts;
}

// A start axis d with a basis (e1, e2) across it and the algebraic circle (c2, r0) of the points
// projected onto that plane; rms: the circle's geometric RMS relative to its radius.
struct ScreenedStart {
  dvec3 d, e1, e2;
  Eigen::Vector2d c2;
  double r0 = 0.0, rms = 0.0;
};

// The starts whose projected points define a circle, most circular first. Refining only the best (the
// others only when it fails) saves a slow solve from each wrong axis.
std::vector<ScreenedStart> screen_starts(const std::vector<dvec3>& local, const std::vector<dvec3>& axes) {
  std::vector<ScreenedStart> screened;
  for (const dvec3& d0 : axes) {
    ScreenedStart st;
    st.d = d0;
    perpendicular_basis(d0, st.e1, st.e2);
    std::vector<Eigen::Vector2d> q;
    q.reserve(local.size());
    for (const auto& p : local) q.emplace_back(glm::dot(p, st.e1), glm::dot(p, st.e2));
    if (!algebraic_circle(q, st.c2, st.r0)) continue;
    double s2 = 0.0;
    for (const auto& x : q) s2 += std::pow((x - st.c2).norm() - st.r0, 2);
    st.rms = std::sqrt(s2 / static_cast<double>(q.size())) / st.r0;
    screened.push_back(st);
  }
  std::sort(screened.begin(), screened.end(),
            [](const ScreenedStart& a, const ScreenedStart& b) { return a.rms < b.rms; });
  return screened;
}

// The parameter blocks of one refinement, set from its start; Ceres updates them in place. The
// cylinder uses d, uv (the axis point in the start's (e1, e2) plane) and rad; the circle c, d and rad.
struct HingeParameters {
  double d[3], rad[1], uv[2], c[3];

  explicit HingeParameters(const ScreenedStart& st) : d{st.d.x, st.d.y, st.d.z}, rad{st.r0}, uv{st.c2(0), st.c2(1)} {
    const dvec3 c0 = st.c2(0) * st.e1 + st.c2(1) * st.e2;
    c[0] = c0.x, c[1] = c0.y, c[2] = c0.z;
  }
};

void add_residuals(ceres::Problem& problem, HingeParameters& x, const ScreenedStart& st,
                   const std::vector<dvec3>& local, const HingeFitOptions& options) {
  for (const auto& p : local) {
    if (options.model == HingeModel::cylinder)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CylinderResidual, 1, 3, 2, 1>(
                                   new CylinderResidual{p, dvec3(0.0), st.e1, st.e2}),
                               make_loss(options.loss), x.d, x.uv, x.rad);
    else
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CircleResidual, 2, 3, 3, 1>(new CircleResidual{p}),
                               make_loss(options.loss), x.c, x.d, x.rad);
  }
  problem.SetManifold(x.d, new ceres::SphereManifold<3>());
  problem.SetParameterLowerBound(x.rad, 0, 0.0);
}

// Sums over the residuals of a fit (the covariance's scale): all, within 3 loss scales, and weighted by
// the loss; res1 and wts1 hold each point's cylinder residual (the circle's radial one) and its weight.
struct ResidualStats {
  double sum2 = 0.0, in2 = 0.0, wsum = 0.0, wr2 = 0.0;
  int inliers = 0, count = 0;
  std::vector<double> res1, wts1;
};

ResidualStats residual_stats(const std::vector<dvec3>& local, const dvec3& x0, const dvec3& axis, double radius,
                             const HingeFitOptions& options) {
  ResidualStats s;
  for (const auto& p : local) {
    const dvec3 v = p - x0;
    double res[2];
    int m = 1;
    if (options.model == HingeModel::cylinder) {
      res[0] = glm::length(glm::cross(v, axis)) - radius;
    } else {
      const double h = glm::dot(v, axis);
      res[0] = h, res[1] = glm::length(v - h * axis) - radius, m = 2;
    }
    s.res1.push_back(res[m - 1]), s.wts1.push_back(loss_weight(options.loss, res[m - 1]));
    for (int k = 0; k < m; ++k) {
      const double e = res[k];
      s.sum2 += e * e, ++s.count;
      if (options.loss.kind == LossKind::none || std::abs(e) <= 3.0 * options.loss.scale_mm)
        s.in2 += e * e, ++s.inliers;
      const double w = loss_weight(options.loss, e);
      s.wsum += w, s.wr2 += w * e * e;
    }
  }
  return s;
}

// The covariances of the axis, the radius and the axis point, scaled by the residual variance; the
// point's never below its cluster-robust covariance (fit_support.h).
void set_covariances(ceres::Problem& problem, const ceres::Covariance& covariance, HingeParameters& x,
                     const ScreenedStart& st, const std::vector<dvec3>& local, double variance,
                     const HingeFitOptions& options, HingeFitResult& r) {
  double dcov[9], rcov[1];
  covariance.GetCovarianceBlock(x.d, x.d, dcov);
  covariance.GetCovarianceBlock(x.rad, x.rad, rcov);
  r.axis_covariance = variance * from_row_major(dcov);
  r.radius_sd_mm = std::sqrt(std::max(0.0, variance * rcov[0]));
  if (options.model == HingeModel::circle) {
    double ccov[9];
    covariance.GetCovarianceBlock(x.c, x.c, ccov);
    r.point_covariance = variance * from_row_major(ccov);
    if (Eigen::MatrixXd v; cluster_robust_covariance(problem, {x.c, x.d, x.rad}, local, 2,
                                                     options.correlation_length_mm, kMinClusters, 0, 3, v, r.clusters))
      r.point_covariance = to_glm_mat(Eigen::Matrix3d(covariance_max(to_eigen(r.point_covariance), v)));
    return;
  }
  // The cylinder's point moves in the (e1, e2) plane: its covariance there, carried into 3-D.
  double uvcov[4];
  covariance.GetCovarianceBlock(x.uv, x.uv, uvcov);
  const dvec3 basis[2] = {st.e1, st.e2};
  glm::dmat3 pc(0.0);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) pc += uvcov[2 * a + b] * glm::outerProduct(basis[a], basis[b]);
  Eigen::Matrix2d model;
  model << uvcov[0], uvcov[1], uvcov[2], uvcov[3];
  model *= variance;
  if (Eigen::MatrixXd v; cluster_robust_covariance(problem, {x.d, x.uv, x.rad}, local, 1, options.correlation_length_mm,
                                                   kMinClusters, 2, 2, v, r.clusters)) {
    const Eigen::MatrixXd m2 = covariance_max(model, v);
    pc = glm::dmat3(0.0);
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) pc += m2(a, b) * glm::outerProduct(basis[a], basis[b]);
    r.point_covariance = pc;
  } else {
    r.point_covariance = variance * pc;
  }
}

// The Ceres fit from one start. On success fills r's fit (axis, point, radius, residuals, covariances,
// coverage) and returns true; on failure returns false, with why in failure when there is a reason.
bool refine_start(const ScreenedStart& st, const std::vector<dvec3>& local, const dvec3& mean,
                  const HingeFitOptions& options, HingeFitResult& r, std::string& failure) {
  HingeParameters x(st);
  ceres::Problem problem;
  add_residuals(problem, x, st, local, options);
  const ceres::Solver::Options so = small_problem_options(options.max_iterations);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    failure = "the Ceres solve failed: " + summary.message;
    return false;
  }
  if (!(summary.final_cost < std::numeric_limits<double>::infinity())) return false;  // no finite cost: no fit

  const dvec3 axis = glm::normalize(dvec3(x.d[0], x.d[1], x.d[2]));
  const dvec3 x0 =
      options.model == HingeModel::cylinder ? x.uv[0] * st.e1 + x.uv[1] * st.e2 : dvec3(x.c[0], x.c[1], x.c[2]);
  const ResidualStats s = residual_stats(local, x0, axis, x.rad[0], options);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = 0;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.d, x.d}, {x.rad, x.rad}};
  if (options.model == HingeModel::cylinder)
    blocks.push_back({x.uv, x.uv});
  else
    blocks.push_back({x.c, x.c});
  if (!covariance.Compute(blocks, &problem)) {
    failure = "the fit's Jacobian is rank-deficient: the points do not determine an axis";
    return false;
  }
  r.iterations = static_cast<int>(summary.iterations.size());
  const int n_params = options.model == HingeModel::cylinder ? 5 : 6;
  double variance = s.wsum > n_params ? s.wr2 / (s.wsum - n_params) : 0.0;
  r.residual_sd_mm = std::sqrt(variance);
  r.correlation_inflation = correlation_inflation(local, s.res1, s.wts1, options.correlation_length_mm);
  variance *= r.correlation_inflation;
  r.rms_residual_all_mm = std::sqrt(s.sum2 / s.count);
  r.rms_residual_mm = s.inliers ? std::sqrt(s.in2 / s.inliers) : 0.0;
  r.inliers = options.model == HingeModel::cylinder ? s.inliers : s.inliers / 2;
  set_covariances(problem, covariance, x, st, local, variance, options, r);
  r.axis = canonical_sign(axis);
  r.point = x0 + mean;
  r.radius_mm = x.rad[0];
  coverage(local, x0, axis, r.arc_deg, r.axial_extent_mm);
  return true;
}

// Why a fitted hinge does not define an axis, or "": too short an arc, a ring for a cylinder, or sds
// above the limits.
std::string identifiability_problem(const HingeFitResult& r, const HingeFitOptions& options) {
  if (r.arc_deg < options.min_arc_deg)
    return fmt::format(
        "the points span an arc of {:.1f} deg around the axis (radius {:.2f} mm), at least {:.1f} "
        "deg needed: too flat to define an axis",
        r.arc_deg, r.radius_mm, options.min_arc_deg);
  if (options.model == HingeModel::cylinder && r.axial_extent_mm < options.min_axial_extent_fraction * r.radius_mm)
    return fmt::format(
        "the points extend {:.3g} mm along the axis, less than {:.3g} of the radius {:.3g} mm: a "
        "ring defines no cylinder axis (use the circle model)",
        r.axial_extent_mm, options.min_axial_extent_fraction, r.radius_mm);
  if (!(r.axis_sd_deg <= options.max_axis_sd_deg))
    return fmt::format(
        "the axis direction's sd {:.3g} deg exceeds the limit {:.3g} deg (the points extend {:.3g} "
        "mm along the axis{})",
        r.axis_sd_deg, options.max_axis_sd_deg, r.axial_extent_mm,
        options.model == HingeModel::cylinder ? "; for a ring of points use the circle model" : "");
  if (!(r.point_sd_mm <= options.max_point_sd_mm))
    return fmt::format("the axis point's sd {:.3g} mm exceeds the limit {:.3g} mm", r.point_sd_mm,
                       options.max_point_sd_mm);
  return "";
}

}  // namespace

std::string to_string(HingeModel model) { return model == HingeModel::circle ? "circle" : "cylinder"; }

HingeModel hinge_model_from_string(const std::string& s) {
  if (s == "cylinder") return HingeModel::cylinder;
  if (s == "circle") return HingeModel::circle;
  throw ConfigError(fmt::format("hinge model '{}' is not one of cylinder, circle", s));
}

std::string HingeFitOptions::validate() const {
  if (const std::string e = loss.validate(); !e.empty()) return e;
  if (min_points < 6) return fmt::format("min_points {} must be >= 6", min_points);
  if (!(min_arc_deg >= 0.0 && min_arc_deg <= 360.0))
    return fmt::format("min_arc_deg {} must be in [0, 360]", min_arc_deg);
  if (!(max_axis_sd_deg > 0.0)) return fmt::format("max_axis_sd_deg {} must be > 0", max_axis_sd_deg);
  if (!(max_point_sd_mm > 0.0)) return fmt::format("max_point_sd_mm {} must be > 0", max_point_sd_mm);
  if (!(min_thickness_fraction >= 0.0 && min_thickness_fraction < 1.0))
    return fmt::format("min_thickness_fraction {} must be in [0, 1)", min_thickness_fraction);
  if (!(min_axial_extent_fraction >= 0.0))
    return fmt::format("min_axial_extent_fraction {} must be >= 0", min_axial_extent_fraction);
  if (!std::isfinite(axis_hint.x + axis_hint.y + axis_hint.z)) return "axis_hint is not finite";
  if (max_iterations < 1) return fmt::format("max_iterations {} must be >= 1", max_iterations);
  if (!(correlation_length_mm >= 0.0) || !std::isfinite(correlation_length_mm))
    return fmt::format("correlation_length_mm {} must be a finite number >= 0", correlation_length_mm);
  return "";
}

CentreEstimate HingeFitResult::centre_estimate() const {
  CentreEstimate e;
  e.joint = joint;
  e.method = "hinge_" + to_string(model);
  e.centre = point;
  e.covariance = point_covariance;
  e.identifiable = identifiable;
  e.reason = reason;
  if (model == HingeModel::cylinder) {
    e.covariance += unidentified_variance_mm2 * glm::outerProduct(axis, axis);
    e.identifiable = false;
    e.reason = identifiable ? "a cylinder fit gives an axis line; the centre along it is not determined" : reason;
  }
  return e;
}

void HingeFitResult::throw_if_unidentifiable() const {
  if (!identifiable)
    throw SolverError(fmt::format("{}: hinge axis ({}) not identifiable: {}", joint, to_string(model), reason));
}

nlohmann::json HingeFitResult::to_json() const {
  nlohmann::json j = {{"joint", joint},
                      {"model", to_string(model)},
                      {"identifiable", identifiable},
                      {"axis", {axis.x, axis.y, axis.z}},
                      {"point_mm", {point.x, point.y, point.z}},
                      {"frame", "LPS"},
                      {"radius_mm", radius_mm},
                      {"radius_sd_mm", radius_sd_mm},
                      {"axis_sd_deg", axis_sd_deg},
                      {"point_sd_mm", point_sd_mm},
                      {"rms_residual_mm", rms_residual_mm},
                      {"rms_residual_all_mm", rms_residual_all_mm},
                      {"residual_sd_mm", residual_sd_mm},
                      {"correlation_inflation", correlation_inflation},
                      {"clusters", clusters},
                      {"arc_deg", arc_deg},
                      {"axial_extent_mm", axial_extent_mm},
                      {"points_used", points_used},
                      {"inliers", inliers},
                      {"iterations", iterations},
                      {"solve_ms", solve_ms}};
  if (!identifiable) j["reason"] = reason;
  return j;
}

HingeFitResult fit_hinge(const std::vector<dvec3>& points, const HingeFitOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("hinge fit: " + e);
  const Stopwatch clock;
  HingeFitResult r;
  r.joint = options.joint;
  r.model = options.model;
  r.points_used = static_cast<int>(points.size());
  auto fail = [&](std::string why) {
    r.identifiable = false;
    r.reason = std::move(why);
    r.solve_ms = clock.ms();
    return r;
  };
  PrincipalAxes pa;
  if (std::string why =
          point_patch_problem(points, options.min_points, options.min_thickness_fraction, false, "hinge", pa);
      !why.empty())
    return fail(std::move(why));
  const dvec3 mean = to_glm(pa.mean);
  std::vector<dvec3> local;  // centred, for conditioning
  local.reserve(points.size());
  for (const auto& p : points) local.push_back(p - mean);

  const std::vector<ScreenedStart> screened = screen_starts(local, start_axes(options, pa));
  if (screened.empty()) return fail("the projected points define no circle along any start axis");
  std::string last_failure = "no start converged";
  bool fitted = false;
  for (const ScreenedStart& st : screened) {
    fitted = refine_start(st, local, mean, options, r, last_failure);
    if (fitted) break;
  }
  if (!fitted) return fail(last_failure);

  r.axis_sd_deg = deg(largest_sd(r.axis_covariance));
  r.point_sd_mm = largest_sd(r.point_covariance);
  r.solve_ms = clock.ms();
  if (std::string why = identifiability_problem(r, options); !why.empty()) return fail(std::move(why));
  r.identifiable = true;
  r.reason.clear();
  return r;
}

}  // namespace ivorybill::rig
