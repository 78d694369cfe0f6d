#include "rig/rigid_registration.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <Eigen/Geometry>

#include "core/error.h"
#include "rig/fit_support.h"
#include "surface/mesh_distance.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
using namespace detail;

// Point-to-plane distance of the moved source point to the target's tangent plane at its match:
// n.(R l + t - q), with l the source point and q the match, both relative to the source centroid.
struct PointToPlane {
  dvec3 l, q, n;
  template <class T>
  bool operator()(const T* quat, const T* t, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rot(quat);
    const Eigen::Matrix<T, 3, 1> p = rot * Eigen::Matrix<T, 3, 1>(T(l.x), T(l.y), T(l.z));
    residual[0] = T(n.x) * (p(0) + t[0] - T(q.x)) + T(n.y) * (p(1) + t[1] - T(q.y)) + T(n.z) * (p(2) + t[2] - T(q.z));
    return true;
  }
};

struct State {
  Eigen::Quaterniond rot = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  // image of the source centroid minus the centroid
};

struct RoundStats {
  double rms = 0.0, overlap = 0.0, score = 0.0, rotation_sd_deg = 0.0, translation_sd_mm = 0.0;
  bool ok = false;
  std::string message;
};

}  // namespace

std::string RigidRegistrationOptions::validate() const {
  if (const std::string e = loss.validate(); !e.empty()) return e;
  if (max_iterations < 1) return fmt::format("max_iterations {} must be >= 1", max_iterations);
  if (start_rounds < 1) return fmt::format("start_rounds {} must be >= 1", start_rounds);
  if (!(convergence_rotation_deg >= 0.0) || !(convergence_translation_mm >= 0.0))
    return "convergence tolerances must be >= 0";
  if (!(max_correspondence_mm > 0.0)) return fmt::format("max_correspondence_mm {} must be > 0", max_correspondence_mm);
  if (!(convergence_displacement_mm >= 0.0)) return "convergence_displacement_mm must be >= 0";
  if (starts_kept < 1 || starts_kept > 5) return fmt::format("starts_kept {} must be in [1, 5]", starts_kept);
  if (max_points < 10) return fmt::format("max_points {} must be >= 10", max_points);
  if (!(max_rms_mm > 0.0)) return fmt::format("max_rms_mm {} must be > 0", max_rms_mm);
  if (!(min_overlap_fraction > 0.0 && min_overlap_fraction <= 1.0))
    return fmt::format("min_overlap_fraction {} must be in (0, 1]", min_overlap_fraction);
  return "";
}

nlohmann::json RigidRegistrationResult::to_json() const {
  nlohmann::json rot = nlohmann::json::array();
  for (int i = 0; i < 3; ++i)
    rot.push_back({transform.rotation[0][i], transform.rotation[1][i], transform.rotation[2][i]});
  return {{"bone", bone},
          {"rotation", rot},
          {"translation_mm", {transform.translation.x, transform.translation.y, transform.translation.z}},
          {"frame", "LPS, source scan -> target scan"},
          {"rotation_deg", rotation_deg},
          {"rotation_sd_deg", rotation_sd_deg},
          {"translation_sd_mm", translation_sd_mm},
          {"rms_mm", rms_mm},
          {"overlap_fraction", overlap_fraction},
          {"points_used", points_used},
          {"iterations", iterations},
          {"start", start},
          {"converged", converged},
          {"solve_ms", solve_ms}};
}

RigidRegistrationResult register_rigid(const std::vector<dvec3>& source, const TriMesh& target,
                                       const RigidRegistrationOptions& options,
                                       const std::optional<RigidTransform>& initial) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("rigid registration: " + e);
  const std::string who = options.bone + ": rigid registration";
  if (source.size() < 10)
    throw InvalidInputError(fmt::format("{}: {} source points, at least 10 needed", who, source.size()));
  if (target.empty()) throw InvalidInputError(who + ": the target mesh has no triangles");
  for (const auto& p : source)
    if (!std::isfinite(p.x + p.y + p.z)) throw InvalidInputError(who + ": a source point is not finite");
  const Stopwatch clock;
  const surface::MeshDistanceField field(target);

  const std::size_t stride = std::max<std::size_t>(1, source.size() / static_cast<std::size_t>(options.max_points));
  std::vector<dvec3> pts;
  for (std::size_t i = 0; i < source.size(); i += stride) pts.push_back(source[i]);
  const PrincipalAxes spa = principal_axes(pts);
  const dvec3 m = to_glm(spa.mean);
  std::vector<dvec3> local;
  for (const auto& p : pts) local.push_back(p - m);
  const std::size_t n = local.size();

  std::vector<dvec3> match(n), normal(n);
  std::vector<double> dist(n);
  auto find_matches = [&](const State& s) {
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      const Eigen::Vector3d x = s.rot * to_eigen(local[i]) + s.t;
      const auto c = field.closest(to_glm(x) + m);
      match[i] = c.point - m;
      normal[i] = field.face_normal(c.triangle);
      dist[i] = c.distance_mm;
    });
  };
  // One ICP round from s: match, solve, (optionally) covariance. Returns the stats of the matches it used.
  auto round = [&](State& s, bool with_covariance) {
    RoundStats st;
    find_matches(s);
    double quat[4] = {s.rot.x(), s.rot.y(), s.rot.z(), s.rot.w()};
    double t[3] = {s.t(0), s.t(1), s.t(2)};
    ceres::Problem problem;
    int used = 0;
    double trunc = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      trunc += std::pow(std::min(dist[i], options.max_correspondence_mm), 2);
      if (dist[i] > options.max_correspondence_mm || glm::dot(normal[i], normal[i]) == 0.0) continue;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PointToPlane, 1, 4, 3>(new PointToPlane{local[i], match[i], normal[i]}),
          make_loss(options.loss), quat, t);
      ++used;
    }
    st.overlap = static_cast<double>(used) / static_cast<double>(n);
    st.score = trunc / static_cast<double>(n);
    if (used < 10) {
      st.message =
          fmt::format("only {} of {} points have a match within {:.3g} mm", used, n, options.max_correspondence_mm);
      return st;
    }
    problem.SetManifold(quat, new ceres::EigenQuaternionManifold());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // 6 unknowns, thousands of rows
    so.max_num_iterations = 10;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      st.message = "the Ceres solve failed: " + summary.message;
      return st;
    }
    s.rot = Eigen::Quaterniond(quat[3], quat[0], quat[1], quat[2]).normalized();
    s.t = Eigen::Vector3d(t[0], t[1], t[2]);
    // Residual statistics at the solution (same pairs).
    double s2 = 0.0, wsum = 0.0, wr2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (dist[i] > options.max_correspondence_mm || glm::dot(normal[i], normal[i]) == 0.0) continue;
      const Eigen::Vector3d x = s.rot * to_eigen(local[i]) + s.t;
      const double e = glm::dot(normal[i], to_glm(x) - match[i]);
      s2 += e * e;
      const double w = loss_weight(options.loss, e);
      wsum += w, wr2 += w * e * e;
    }
    st.rms = std::sqrt(s2 / used);
    st.ok = true;
    if (with_covariance) {
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::DENSE_SVD;
      co.null_space_rank = -1;  // a bone of revolution leaves its spin free; report it as a large sd
      ceres::Covariance cov(co);
      const std::vector<std::pair<const double*, const double*>> blocks = {{quat, quat}, {t, t}};
      if (cov.Compute(blocks, &problem)) {
        const double variance = wsum > 6.0 ? wr2 / (wsum - 6.0) : 0.0;
        double qc[9], tc[9];
        cov.GetCovarianceBlockInTangentSpace(quat, quat, qc);
        cov.GetCovarianceBlock(t, t, tc);
        // The quaternion manifold's tangent vector is half the rotation vector.
        st.rotation_sd_deg = deg(2.0 * std::sqrt(std::max(0.0, variance * eigenvalues(from_row_major(qc))(2))));
        st.translation_sd_mm = std::sqrt(std::max(0.0, variance * eigenvalues(from_row_major(tc))(2)));
      } else {
        st.rotation_sd_deg = st.translation_sd_mm = std::numeric_limits<double>::infinity();
      }
    }
    return st;
  };
  auto turned_deg = [](const State& a, const State& b) { return deg(a.rot.angularDistance(b.rot)); };
  // A round that moves the pose less than the tolerances, or that returns it to where it was two rounds
  // before (the matches flipping between two sets of a staircase surface), has converged.
  // Or, with convergence_displacement_mm, that moves the points by less than that (RMS): the spin of a bone
  // that is nearly a body of revolution wanders by a degree per round without moving its surface.
  auto settled = [&](const State& a, const State& b) {
    if (turned_deg(a, b) <= options.convergence_rotation_deg && (b.t - a.t).norm() <= options.convergence_translation_mm)
      return true;
    if (options.convergence_displacement_mm <= 0.0) return false;
    const Eigen::Matrix3d ra = a.rot.toRotationMatrix(), rb = b.rot.toRotationMatrix();
    double s2 = 0.0;
    for (const auto& l : local) s2 += ((rb - ra) * to_eigen(l) + (b.t - a.t)).squaredNorm();
    return std::sqrt(s2 / static_cast<double>(local.size())) <= options.convergence_displacement_mm;
  };

  // The result of a final state: a last round for the covariance at its pairs, the transform, and the
  // checks that it is a fit at all (converged, enough overlap, RMS within the limit).
  auto finish = [&](State s, int start, int iterations, bool converged) {
    RigidRegistrationResult r;
    r.bone = options.bone;
    r.start = start;
    r.points_used = static_cast<int>(n);
    r.converged = converged;
    r.iterations = iterations;
    const RoundStats st = round(s, true);
    if (!st.ok) throw SolverError(fmt::format("{} failed in the final round: {}", who, st.message));
    r.rms_mm = st.rms;
    r.overlap_fraction = st.overlap;
    r.rotation_sd_deg = st.rotation_sd_deg;
    r.translation_sd_mm = st.translation_sd_mm;
    const Eigen::Matrix3d rm = s.rot.toRotationMatrix();
    r.transform.rotation = to_glm_mat(rm);
    r.transform.translation = to_glm(Eigen::Vector3d(to_eigen(m) + s.t - rm * to_eigen(m)));
    r.rotation_deg = rotation_angle_deg(r.transform.rotation);
    r.solve_ms = clock.ms();
    if (!r.converged)
      throw SolverError(
          fmt::format("{} did not converge in {} rounds (last round still moved; RMS {:.3g} mm, overlap "
                      "{:.0f} %)",
                      who, options.max_iterations, r.rms_mm, 100.0 * r.overlap_fraction));
    if (r.overlap_fraction < options.min_overlap_fraction)
      throw SolverError(fmt::format(
          "{} converged to a poor fit: only {:.0f} % of the points lie within {:.3g} mm of the "
          "target surface, at least {:.0f} % needed",
          who, 100.0 * r.overlap_fraction, options.max_correspondence_mm, 100.0 * options.min_overlap_fraction));
    if (r.rms_mm > options.max_rms_mm)
      throw SolverError(fmt::format(
          "{} converged to a poor fit: RMS point-to-plane distance {:.3g} mm above the limit {:.3g} mm", who,
          r.rms_mm, options.max_rms_mm));
    return r;
  };

  // Starts.
  std::vector<State> starts;
  std::vector<int> start_ids = {0, 1, 2, 3, 4};
  if (initial) {
    State s;
    const Eigen::Matrix3d r = to_eigen(initial->rotation);
    s.rot = Eigen::Quaterniond(r).normalized();
    s.t = to_eigen(initial->apply(m) - m);
    starts.push_back(s);
  } else {
    starts.emplace_back();
    if (options.try_principal_axes_starts) {
      const PrincipalAxes tpa = principal_axes(target.vertices);
      Eigen::Matrix3d fs = spa.axes, ft = tpa.axes;
      if (fs.determinant() < 0) fs.col(0) = -fs.col(0);
      if (ft.determinant() < 0) ft.col(0) = -ft.col(0);
      for (const Eigen::Vector3d& sgn : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                         Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)}) {
        State s;
        s.rot = Eigen::Quaterniond(Eigen::Matrix3d(ft * sgn.asDiagonal() * fs.transpose())).normalized();
        s.t = tpa.mean - spa.mean;
        starts.push_back(s);
      }
    }
  }
  // Keep the two starts whose matches are closest before any solve (the principal-axes candidates differ
  // by half turns, which the truncated match distance tells apart on any bone that is not symmetric).
  const std::size_t keep = static_cast<std::size_t>(options.starts_kept);
  if (starts.size() > keep) {
    std::vector<std::pair<double, std::size_t>> pre;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      find_matches(starts[k]);
      double trunc = 0.0;
      for (std::size_t i = 0; i < n; ++i) trunc += std::pow(std::min(dist[i], options.max_correspondence_mm), 2);
      pre.emplace_back(trunc, k);
    }
    std::sort(pre.begin(), pre.end());
    std::vector<State> kept;
    std::vector<int> kept_ids;
    for (std::size_t k = 0; k < keep; ++k)
      kept.push_back(starts[pre[k].second]), kept_ids.push_back(static_cast<int>(pre[k].second));
    starts = kept;
    start_ids = kept_ids;
  }
  // Every kept start run to the end; the lowest truncated score of the converged ones wins (a bone that is
  // nearly a body of revolution has several local minima a few rounds cannot tell apart).
  if (options.converge_every_start && starts.size() > 1) {
    int best_k = -1;
    bool best_converged = false;
    double best_final = std::numeric_limits<double>::infinity();
    State best_state;
    int best_iterations = 0;
    std::string message;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      State s = starts[k];
      bool converged = false, ok = true;
      int it = 0;
      State older = s;
      for (; it < options.max_iterations; ++it) {
        const State old = s;
        const RoundStats st = round(s, false);
        if (!st.ok) {
          ok = false, message = st.message;
          break;
        }
        if (settled(old, s) || (it > 0 && settled(older, s))) {
          converged = true, ++it;
          break;
        }
        older = old;
      }
      if (!ok) continue;
      find_matches(s);
      double trunc = 0.0;
      for (std::size_t i = 0; i < n; ++i) trunc += std::pow(std::min(dist[i], options.max_correspondence_mm), 2);
      trunc /= static_cast<double>(n);
      if ((converged && !best_converged) || (converged == best_converged && trunc < best_final))
        best_k = static_cast<int>(k), best_converged = converged, best_final = trunc, best_state = s,
        best_iterations = it;
    }
    if (best_k < 0) throw SolverError(fmt::format("{} did not converge from any start: {}", who, message));
    starts = {best_state};
    start_ids = {start_ids[static_cast<std::size_t>(best_k)]};
    if (best_converged) return finish(best_state, start_ids[0], best_iterations, true);
  }
  const int pre_rounds = starts.size() > 1 ? std::min(options.start_rounds, options.max_iterations) : 0;
  int best = -1;
  double best_score = std::numeric_limits<double>::infinity();
  std::string last_message;
  for (std::size_t k = 0; k < starts.size() && pre_rounds > 0; ++k) {
    RoundStats st;
    for (int it = 0; it < pre_rounds; ++it) {
      st = round(starts[k], false);
      if (!st.ok) break;
    }
    if (!st.ok) {
      last_message = st.message;
      continue;
    }
    if (st.score < best_score) best_score = st.score, best = static_cast<int>(k);
  }
  if (pre_rounds == 0) best = 0;
  if (best < 0) throw SolverError(fmt::format("{} did not converge from any start: {}", who, last_message));

  State s = starts[static_cast<std::size_t>(best)];
  bool converged = false;
  int it = pre_rounds;
  State older = s;
  for (; it < options.max_iterations; ++it) {
    const State old = s;
    const RoundStats st = round(s, false);
    if (!st.ok) throw SolverError(fmt::format("{} failed in round {}: {}", who, it + 1, st.message));
    if (settled(old, s) || (it > pre_rounds && settled(older, s))) {
      converged = true;
      ++it;
      break;
    }
    older = old;
  }
  return finish(s, start_ids[static_cast<std::size_t>(best)], it, converged);
}

}  // namespace ivorybill::rig
