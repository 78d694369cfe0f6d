#include "rig/centre_estimate.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "rig/fit_support.h"

namespace ivorybill::rig {

namespace detail {

PrincipalAxes principal_axes(const std::vector<glm::dvec3>& points) {
  PrincipalAxes pa;
  if (points.empty()) return pa;
  for (const auto& p : points) pa.mean += to_eigen(p);
  pa.mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d d = to_eigen(p) - pa.mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(points.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  pa.variances = eig.eigenvalues().cwiseMax(0.0);
  pa.axes = eig.eigenvectors();
  return pa;
}

std::string point_patch_problem(const std::vector<glm::dvec3>& points, int min_points, double min_thickness_fraction,
                                bool needs_depth, const char* fit, PrincipalAxes& axes) {
  for (const auto& p : points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return "a point is not finite (NaN or infinite coordinate)";
  if (static_cast<int>(points.size()) < min_points)
    return fmt::format("{} points, at least {} needed for a{} {} fit", points.size(), min_points,
                       std::string("aeiou").find(fit[0]) != std::string::npos ? "n" : "", fit);
  axes = principal_axes(points);
  const Eigen::Vector3d sd = axes.variances.cwiseSqrt();
  if (!(sd(2) > 0.0)) return "all points coincide";
  if (sd(1) < min_thickness_fraction * sd(2))
    return fmt::format("the points are collinear (principal sds {:.3g}, {:.3g}, {:.3g} mm)", sd(2), sd(1), sd(0));
  if (needs_depth && sd(0) < min_thickness_fraction * sd(2))
    return fmt::format(
        "the points are coplanar (principal sds {:.3g}, {:.3g}, {:.3g} mm): a flat patch defines no centre", sd(2),
        sd(1), sd(0));
  return "";
}

ceres::LossFunction* make_loss(const RobustLoss& loss) {
  switch (loss.kind) {
    case LossKind::huber:
      return new ceres::HuberLoss(loss.scale_mm);
    case LossKind::cauchy:
      return new ceres::CauchyLoss(loss.scale_mm);
    case LossKind::none:
      break;
  }
  return nullptr;
}

double loss_weight(const RobustLoss& loss, double r) {
  const double s = r * r, a2 = loss.scale_mm * loss.scale_mm;
  switch (loss.kind) {
    case LossKind::huber:
      return s <= a2 ? 1.0 : loss.scale_mm / std::sqrt(s);
    case LossKind::cauchy:
      return 1.0 / (1.0 + s / a2);
    case LossKind::none:
      break;
  }
  return 1.0;
}

glm::dmat3 from_row_major(const double* a) {
  glm::dmat3 m(0.0);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[j][i] = a[3 * i + j];
  return m;
}

Eigen::Vector3d eigenvalues(const glm::dmat3& m) {
  Eigen::Matrix3d e = to_eigen(m);
  e = 0.5 * (e + e.transpose());
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(e, Eigen::EigenvaluesOnly).eigenvalues();
}

}  // namespace detail

std::string RobustLoss::validate() const {
  if (kind != LossKind::none && !(scale_mm > 0.0)) return fmt::format("loss scale_mm {} must be > 0", scale_mm);
  return "";
}

LossKind loss_kind_from_string(const std::string& s) {
  if (s == "none") return LossKind::none;
  if (s == "huber") return LossKind::huber;
  if (s == "cauchy") return LossKind::cauchy;
  throw ConfigError(fmt::format("robust loss '{}' is not one of none, huber, cauchy", s));
}

std::string to_string(LossKind kind) {
  switch (kind) {
    case LossKind::huber:
      return "huber";
    case LossKind::cauchy:
      return "cauchy";
    case LossKind::none:
      break;
  }
  return "none";
}

double CentreEstimate::sd_mm() const {
  const Eigen::Vector3d ev = detail::eigenvalues(covariance);
  return std::sqrt(std::max(0.0, ev(2)));
}

void CentreEstimate::throw_if_unidentifiable() const {
  if (!identifiable)
    throw SolverError(fmt::format("{}: {} centre not identifiable: {}", joint.empty() ? "joint" : joint,
                                  method.empty() ? "estimated" : method, reason));
}

nlohmann::json CentreEstimate::to_json() const {
  nlohmann::json cov = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) cov.push_back({covariance[0][i], covariance[1][i], covariance[2][i]});
  nlohmann::json j = {{"joint", joint},
                      {"method", method},
                      {"identifiable", identifiable},
                      {"centre_mm", {centre.x, centre.y, centre.z}},
                      {"frame", "LPS"},
                      {"covariance_mm2", cov},
                      {"sd_mm", sd_mm()},
                      {"sd_definition", "sqrt of the largest eigenvalue of the centre covariance"}};
  if (!identifiable) j["reason"] = reason;
  return j;
}

nlohmann::json CombinedEstimate::to_json() const {
  return {{"estimate", estimate.to_json()},
          {"chi2", chi2},
          {"dof", dof},
          {"consistent", consistent},
          {"covariance_scale", covariance_scale},
          {"mahalanobis", mahalanobis}};
}

CombinedEstimate combine_estimates(const std::vector<CentreEstimate>& estimates, const std::string& joint) {
  CombinedEstimate out;
  out.estimate.joint = joint.empty() && !estimates.empty() ? estimates.front().joint : joint;
  out.estimate.method = "combined";
  if (estimates.empty()) {
    out.estimate.reason = "no estimates to combine";
    return out;
  }
  // Information of each estimate over the directions it determines (pseudo-inverse of the covariance).
  const double cutoff = unidentified_variance_mm2 / 10.0;
  std::vector<Eigen::Matrix3d> info(estimates.size());
  std::vector<int> rank(estimates.size(), 0);
  Eigen::Matrix3d total = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  std::string names;
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    const auto& e = estimates[k];
    names += (k ? ", " : "") + e.method;
    Eigen::Matrix3d c = detail::to_eigen(e.covariance);
    c = 0.5 * (c + c.transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    Eigen::Matrix3d w = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const double v = eig.eigenvalues()(i);
      if (v > 0.0 && v < cutoff && std::isfinite(v)) {
        w += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / v;
        ++rank[k];
      }
    }
    info[k] = w;
    total += w;
    rhs += w * detail::to_eigen(e.centre);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(total);
  const Eigen::Vector3d lam = eig.eigenvalues();
  // Invert over the determined directions; undetermined ones get the unidentified variance around the
  // mean of the inputs' centres.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& e : estimates) mean += detail::to_eigen(e.centre);
  mean /= static_cast<double>(estimates.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int determined = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d v = eig.eigenvectors().col(i);
    if (lam(i) > 1.0 / cutoff) {
      cov += v * v.transpose() / lam(i);
      centre += v * (v.dot(rhs) / lam(i));
      ++determined;
    } else {
      cov += v * v.transpose() * unidentified_variance_mm2;
      centre += v * v.dot(mean);
    }
  }
  out.estimate.centre = detail::to_glm(centre);
  out.estimate.covariance = detail::to_glm_mat(cov);
  out.estimate.identifiable = determined == 3;
  if (!out.estimate.identifiable)
    out.estimate.reason =
        fmt::format("the estimates ({}) together determine only {} of 3 directions", names, determined);
  int dof = -determined;
  double worst = 0.0;
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    const Eigen::Vector3d d = detail::to_eigen(estimates[k].centre) - centre;
    const double m2 = d.dot(info[k] * d);
    out.chi2 += m2;
    dof += rank[k];
    out.mahalanobis.push_back(std::sqrt(std::max(0.0, m2)));
    if (rank[k] > 0) worst = std::max(worst, m2 / rank[k]);
  }
  out.dof = dof;
  out.consistent = worst <= 9.0;
  // Inconsistent inputs: at least one of them is off by more than its covariance says, and which one cannot be
  // told. The combined covariance is scaled by chi2 / dof (the Birge ratio squared, as the Particle Data Group
  // scales discrepant measurements), so the reported sd covers the disagreement instead of hiding it.
  if (!out.consistent && dof > 0 && out.chi2 > dof) {
    out.covariance_scale = out.chi2 / dof;
    out.estimate.covariance *= out.covariance_scale;
  }
  return out;
}

CentreEstimate with_sd_floor(CentreEstimate e, double floor_mm) {
  if (floor_mm <= 0.0) return e;
  Eigen::Matrix3d c = detail::to_eigen(e.covariance);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (c + c.transpose()));
  const Eigen::Vector3d clamped = eig.eigenvalues().cwiseMax(floor_mm * floor_mm);
  c = eig.eigenvectors() * clamped.asDiagonal() * eig.eigenvectors().transpose();
  e.covariance = detail::to_glm_mat(c);
  return e;
}

double sd_across(const glm::dmat3& covariance, const glm::dvec3& direction) {
  const glm::dmat3 p = glm::dmat3(1.0) - glm::outerProduct(direction, direction);
  return std::sqrt(std::max(0.0, detail::eigenvalues(p * covariance * p)(2)));
}

}  // namespace ivorybill::rig
