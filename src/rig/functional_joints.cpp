#include "rig/functional_joints.h"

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

// The stacked SCoRE/SARA system and its SVD, shared by both estimators.
struct System {
  int poses = 0;
  Eigen::MatrixXd m;  // 3K x 6: [R_A^k, -R_B^k]
  Eigen::VectorXd b;  // t_B^k - t_A^k
  Eigen::VectorXd s;  // singular values, descending
  Eigen::MatrixXd u, v;
  int rank = 0;
  double max_rotation_deg = 0.0;
  Eigen::Matrix<double, 3, 6> j;  // x = (c_A, c_B) -> reference-pose specimen frame: (R_A c_A + R_B c_B) / 2
  Eigen::Vector3d offset;         // (t_A + t_B) / 2 of the reference pose
};

void check_rotation(const glm::dmat3& r, const std::string& who, const char* bone, std::size_t k) {
  const Eigen::Matrix3d e = to_eigen(r);
  if (!e.allFinite() || (e.transpose() * e - Eigen::Matrix3d::Identity()).norm() > 1e-6 || e.determinant() < 0.0)
    throw InvalidInputError(
        fmt::format("{}: the {} bone's rotation in pose {} is not a proper rotation", who, bone, k));
}

System build(const std::vector<RigidTransform>& pa, const std::vector<RigidTransform>& pb,
             const FunctionalJointOptions& o, const std::string& who) {
  if (pa.size() != pb.size())
    throw InvalidInputError(fmt::format("{}: {} parent poses but {} child poses", who, pa.size(), pb.size()));
  if (pa.size() < 2) throw InvalidInputError(fmt::format("{}: {} pose(s), at least 2 needed", who, pa.size()));
  if (o.reference_pose < 0 || o.reference_pose >= static_cast<int>(pa.size()))
    throw ConfigError(fmt::format("{}: reference_pose {} is not in [0, {})", who, o.reference_pose, pa.size()));
  System sys;
  sys.poses = static_cast<int>(pa.size());
  sys.m.resize(3 * sys.poses, 6);
  sys.b.resize(3 * sys.poses);
  for (std::size_t k = 0; k < pa.size(); ++k) {
    check_rotation(pa[k].rotation, who, "parent", k);
    check_rotation(pb[k].rotation, who, "child", k);
    const auto r = static_cast<Eigen::Index>(3 * k);
    sys.m.block<3, 3>(r, 0) = to_eigen(pa[k].rotation);
    sys.m.block<3, 3>(r, 3) = -to_eigen(pb[k].rotation);
    sys.b.segment<3>(r) = to_eigen(pb[k].translation - pa[k].translation);
  }
  // Relative rotations (child in parent frame) of every pose against the reference.
  const auto ref = static_cast<std::size_t>(o.reference_pose);
  const glm::dmat3 rel_ref = glm::transpose(pa[ref].rotation) * pb[ref].rotation;
  for (std::size_t k = 0; k < pa.size(); ++k) {
    const glm::dmat3 rel = glm::transpose(pa[k].rotation) * pb[k].rotation;
    sys.max_rotation_deg = std::max(sys.max_rotation_deg, rotation_angle_deg(rel * glm::transpose(rel_ref)));
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(sys.m, Eigen::ComputeThinU | Eigen::ComputeFullV);
  sys.s = svd.singularValues();
  sys.u = svd.matrixU();
  sys.v = svd.matrixV();
  for (int i = 0; i < 6; ++i)
    if (sys.s(i) > o.rank_tolerance * sys.s(0)) ++sys.rank;
  sys.j.block<3, 3>(0, 0) = 0.5 * to_eigen(pa[ref].rotation);
  sys.j.block<3, 3>(0, 3) = 0.5 * to_eigen(pb[ref].rotation);
  sys.offset = 0.5 * to_eigen(pa[ref].translation + pb[ref].translation);
  return sys;
}

// Least squares over the first `dims` singular directions, with the residual variance (floored by the
// a priori pose sd): x, its covariance, the residual RMS and the sd used.
void solve(const System& sys, int dims, const FunctionalJointOptions& o, Eigen::VectorXd& x, Eigen::MatrixXd& cov,
           double& rms, double& sd) {
  x = Eigen::VectorXd::Zero(6);
  Eigen::MatrixXd info_inv = Eigen::MatrixXd::Zero(6, 6);
  for (int i = 0; i < dims; ++i) {
    x += sys.v.col(i) * (sys.u.col(i).dot(sys.b) / sys.s(i));
    info_inv += sys.v.col(i) * sys.v.col(i).transpose() / (sys.s(i) * sys.s(i));
  }
  const double rss = (sys.m * x - sys.b).squaredNorm();
  const int rows = 3 * sys.poses;
  rms = std::sqrt(rss / rows);
  const double variance = rows > dims ? rss / (rows - dims) : 0.0;
  sd = std::sqrt(std::max(variance, o.pose_sd_mm * o.pose_sd_mm));
  cov = sd * sd * info_inv;
}

dvec3 canonical_sign(dvec3 d) {
  const dvec3 a = glm::abs(d);
  const int k = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
  return d[k] < 0.0 ? -d : d;
}

// Rotation axis (unit) of a rotation matrix from its skew part; zero for (near) identity.
dvec3 rotation_axis(const glm::dmat3& r) {
  const dvec3 w(r[1][2] - r[2][1], r[2][0] - r[0][2], r[0][1] - r[1][0]);  // 2 sin(angle) axis
  const double l = glm::length(w);
  return l > 1e-12 ? w / l : dvec3(0.0);
}

}  // namespace

std::string FunctionalJointOptions::validate() const {
  if (!(min_rotation_deg >= 0.0 && min_rotation_deg < 180.0))
    return fmt::format("min_rotation_deg {} must be in [0, 180)", min_rotation_deg);
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0))
    return fmt::format("rank_tolerance {} must be in (0, 1)", rank_tolerance);
  if (!(max_sd_mm > 0.0)) return fmt::format("max_sd_mm {} must be > 0", max_sd_mm);
  if (!(pose_sd_mm >= 0.0)) return fmt::format("pose_sd_mm {} must be >= 0", pose_sd_mm);
  if (!(max_hinge_ratio > 0.0 && max_hinge_ratio <= 1.0))
    return fmt::format("max_hinge_ratio {} must be in (0, 1]", max_hinge_ratio);
  if (prior && !std::isfinite(prior->x + prior->y + prior->z)) return "prior is not finite";
  return "";
}

nlohmann::json ScoreResult::to_json() const {
  nlohmann::json j = {{"estimate", estimate.to_json()},
                      {"line_only", line_only},
                      {"centre_in_parent_mm", {centre_in_parent.x, centre_in_parent.y, centre_in_parent.z}},
                      {"centre_in_child_mm", {centre_in_child.x, centre_in_child.y, centre_in_child.z}},
                      {"rms_mm", rms_mm},
                      {"residual_sd_mm", residual_sd_mm},
                      {"max_relative_rotation_deg", max_relative_rotation_deg},
                      {"poses", poses},
                      {"singular_values", singular_values}};
  if (line_only) j["line_direction"] = {line_direction.x, line_direction.y, line_direction.z};
  return j;
}

CentreEstimate SaraResult::line_estimate() const {
  CentreEstimate e;
  e.joint = joint;
  e.method = "sara";
  e.centre = point;
  e.covariance = point_covariance + unidentified_variance_mm2 * glm::outerProduct(axis, axis);
  e.identifiable = false;
  e.reason = identifiable ? "a hinge axis is a line; the centre along it is not determined" : reason;
  return e;
}

void SaraResult::throw_if_unidentifiable() const {
  if (!identifiable) throw SolverError(fmt::format("{}: SARA axis not identifiable: {}", joint, reason));
}

nlohmann::json SaraResult::to_json() const {
  nlohmann::json j = {{"joint", joint},
                      {"identifiable", identifiable},
                      {"axis", {axis.x, axis.y, axis.z}},
                      {"point_mm", {point.x, point.y, point.z}},
                      {"frame", "LPS, reference pose"},
                      {"axis_in_parent", {axis_in_parent.x, axis_in_parent.y, axis_in_parent.z}},
                      {"axis_in_child", {axis_in_child.x, axis_in_child.y, axis_in_child.z}},
                      {"point_sd_mm", point_sd_mm},
                      {"axis_spread_deg", axis_spread_deg},
                      {"hinge_ratio", hinge_ratio},
                      {"rms_mm", rms_mm},
                      {"max_relative_rotation_deg", max_relative_rotation_deg},
                      {"poses", poses}};
  if (!identifiable) j["reason"] = reason;
  return j;
}

ScoreResult score_centre(const std::vector<RigidTransform>& parent_poses,
                         const std::vector<RigidTransform>& child_poses, const FunctionalJointOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("SCoRE: " + e);
  const std::string who = options.joint + ": SCoRE";
  const System sys = build(parent_poses, child_poses, options, who);
  ScoreResult r;
  r.estimate.joint = options.joint;
  r.estimate.method = "score";
  r.poses = sys.poses;
  r.max_relative_rotation_deg = sys.max_rotation_deg;
  for (int i = 0; i < 6; ++i) r.singular_values.push_back(sys.s(i));
  if (sys.max_rotation_deg < options.min_rotation_deg || sys.rank < 5) {
    r.estimate.reason = fmt::format(
        "the bones rotate at most {:.2f} deg relative to each other over {} poses (at least {:.1f} deg needed): no "
        "centre or axis is determined",
        sys.max_rotation_deg, sys.poses, options.min_rotation_deg);
    r.estimate.covariance = glm::dmat3(unidentified_variance_mm2);
    return r;
  }

  Eigen::VectorXd x;
  Eigen::MatrixXd cov;
  if (sys.rank == 6) {
    solve(sys, 6, options, x, cov, r.rms_mm, r.residual_sd_mm);
    const Eigen::Matrix3d cw = sys.j * cov * sys.j.transpose();
    r.estimate.centre = to_glm(Eigen::Vector3d(sys.j * x + sys.offset));
    r.estimate.covariance = to_glm_mat(cw);
    r.centre_in_parent = to_glm(Eigen::Vector3d(x.head<3>()));
    r.centre_in_child = to_glm(Eigen::Vector3d(x.tail<3>()));
    if (r.estimate.sd_mm() <= options.max_sd_mm) {
      r.estimate.identifiable = true;
      return r;
    }
  }
  // A line: the weakest direction is free (exactly, for two poses or coaxial rotations).
  r.line_only = true;
  solve(sys, 5, options, x, cov, r.rms_mm, r.residual_sd_mm);
  const Eigen::VectorXd v6 = sys.v.col(5);
  const Eigen::Vector3d jd = sys.j * v6;
  const Eigen::Vector3d c0 = sys.j * x + sys.offset;
  const double l2 = jd.squaredNorm();
  double lambda = 0.0;
  if (l2 > 0.0)
    lambda = (Eigen::Vector3d(options.prior ? to_eigen(*options.prior) : Eigen::Vector3d::Zero()) - c0).dot(jd) / l2;
  x += lambda * v6;
  const Eigen::Vector3d d = l2 > 0.0 ? Eigen::Vector3d(jd / std::sqrt(l2)) : Eigen::Vector3d::UnitZ();
  r.line_direction = canonical_sign(to_glm(d));
  r.estimate.centre = to_glm(Eigen::Vector3d(c0 + lambda * jd));
  r.estimate.covariance =
      to_glm_mat(Eigen::Matrix3d(sys.j * cov * sys.j.transpose() + unidentified_variance_mm2 * d * d.transpose()));
  r.centre_in_parent = to_glm(Eigen::Vector3d(x.head<3>()));
  r.centre_in_child = to_glm(Eigen::Vector3d(x.tail<3>()));
  r.estimate.identifiable = false;
  r.estimate.reason = fmt::format(
      "{} poses{} determine the centre only up to a line along the relative rotation axis ({:.3f}, {:.3f}, {:.3f}); "
      "the point given is the line's point closest to {}",
      sys.poses, sys.poses == 2 ? " (one relative rotation)" : " with (nearly) coaxial rotations", r.line_direction.x,
      r.line_direction.y, r.line_direction.z, options.prior ? "the prior" : "the frame origin (no prior given)");
  return r;
}

SaraResult sara_axis(const std::vector<RigidTransform>& parent_poses, const std::vector<RigidTransform>& child_poses,
                     const FunctionalJointOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("SARA: " + e);
  const std::string who = options.joint + ": SARA";
  const System sys = build(parent_poses, child_poses, options, who);
  SaraResult r;
  r.joint = options.joint;
  r.poses = sys.poses;
  r.max_relative_rotation_deg = sys.max_rotation_deg;
  r.hinge_ratio = sys.s(4) > 0.0 ? sys.s(5) / sys.s(4) : 1.0;
  if (sys.max_rotation_deg < options.min_rotation_deg || sys.rank < 5) {
    r.reason = fmt::format(
        "the bones rotate at most {:.2f} deg relative to each other over {} poses (at least {:.1f} deg needed): no "
        "axis is determined",
        sys.max_rotation_deg, sys.poses, options.min_rotation_deg);
    return r;
  }
  Eigen::VectorXd x;
  Eigen::MatrixXd cov;
  solve(sys, 5, options, x, cov, r.rms_mm, r.point_sd_mm);
  const Eigen::VectorXd v6 = sys.v.col(5);
  const Eigen::Vector3d jd = sys.j * v6;
  const Eigen::Vector3d c0 = sys.j * x + sys.offset;
  const double l2 = jd.squaredNorm();
  const double lambda =
      (Eigen::Vector3d(options.prior ? to_eigen(*options.prior) : Eigen::Vector3d::Zero()) - c0).dot(jd) / l2;
  x += lambda * v6;
  dvec3 axis = to_glm(Eigen::Vector3d(jd / std::sqrt(l2)));
  const dvec3 canon = canonical_sign(axis);
  const double sign = glm::dot(canon, axis) < 0.0 ? -1.0 : 1.0;
  r.axis = canon;
  r.axis_in_parent = sign * glm::normalize(to_glm(Eigen::Vector3d(v6.head<3>())));
  r.axis_in_child = sign * glm::normalize(to_glm(Eigen::Vector3d(v6.tail<3>())));
  r.point = to_glm(Eigen::Vector3d(c0 + lambda * jd));
  r.point_covariance = to_glm_mat(Eigen::Matrix3d(sys.j * cov * sys.j.transpose()));
  r.point_sd_mm = std::sqrt(std::max(0.0, eigenvalues(r.point_covariance)(2)));
  // Spread of the per-pose relative rotation axes (child in parent frame, pose k against the reference).
  const auto ref = static_cast<std::size_t>(options.reference_pose);
  const glm::dmat3 rel_ref = glm::transpose(parent_poses[ref].rotation) * child_poses[ref].rotation;
  double s2 = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < parent_poses.size(); ++k) {
    if (k == ref) continue;
    const glm::dmat3 rel = glm::transpose(parent_poses[k].rotation) * child_poses[k].rotation;
    const dvec3 ak = rotation_axis(rel * glm::transpose(rel_ref));
    if (glm::length(ak) == 0.0) continue;
    const double c = std::min(1.0, std::abs(glm::dot(ak, r.axis_in_parent)));
    s2 += std::pow(deg(std::acos(c)), 2), ++count;
  }
  r.axis_spread_deg = count ? std::sqrt(s2 / count) : 0.0;
  if (r.hinge_ratio > options.max_hinge_ratio) {
    r.reason = fmt::format(
        "the motion has no fixed axis (smallest / second-smallest singular value {:.3g} above {:.3g}; relative "
        "rotation "
        "axes spread {:.2f} deg): not a hinge, use SCoRE",
        r.hinge_ratio, options.max_hinge_ratio, r.axis_spread_deg);
    return r;
  }
  r.identifiable = true;
  return r;
}

}  // namespace ivorybill::rig
