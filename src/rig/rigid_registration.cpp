#include "rig/rigid_registration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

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

// Source points relative to their centroid and their matches of the last round.
struct Level {
  std::vector<dvec3> local, match, normal;
  std::vector<double> dist;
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
  if (coarse_points != 0 && coarse_points < 10)
    return fmt::format("coarse_points {} must be 0 (all points) or >= 10", coarse_points);
  if (!(prune_start_ratio == 0.0 || prune_start_ratio >= 1.0))
    return fmt::format("prune_start_ratio {} must be 0 (no pruning) or >= 1", prune_start_ratio);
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
          {"rounds_total", rounds_total},
          {"starts_pruned", starts_pruned},
          {"converged", converged},
          {"solve_ms", solve_ms}};
}

bool start_is_hopeless(double score_mm2, double best_score_mm2, const RigidRegistrationOptions& options) {
  if (!(options.prune_start_ratio > 0.0)) return false;
  const double floor = options.loss.scale_mm * options.loss.scale_mm;
  return score_mm2 > floor && score_mm2 > options.prune_start_ratio * best_score_mm2;
}

namespace {

// The registration from the given starts (source -> target), or, when there are none, from the identity and the
// principal-axes alignments with target_vertices.
RigidRegistrationResult register_from_starts(const std::vector<dvec3>& source, const surface::MeshDistanceField& field,
                                             const std::vector<dvec3>& target_vertices,
                                             const RigidRegistrationOptions& options,
                                             const std::vector<RigidTransform>& given_starts) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("rigid registration: " + e);
  const std::string who = options.bone + ": rigid registration";
  if (source.size() < 10)
    throw InvalidInputError(fmt::format("{}: {} source points, at least 10 needed", who, source.size()));
  for (const auto& p : source)
    if (!std::isfinite(p.x + p.y + p.z)) throw InvalidInputError(who + ": a source point is not finite");
  const Stopwatch clock;

  const std::size_t stride = std::max<std::size_t>(1, source.size() / static_cast<std::size_t>(options.max_points));
  std::vector<dvec3> pts;
  for (std::size_t i = 0; i < source.size(); i += stride) pts.push_back(source[i]);
  const PrincipalAxes spa = principal_axes(pts);
  const dvec3 m = to_glm(spa.mean);
  // The points (relative to their centroid) and the buffers of their matches, at two resolutions: all
  // points (fine) and an evenly strided subset for the start rounds (coarse; the fine level itself when
  // coarse_points is 0 or not below the number of points).
  Level fine;
  for (const auto& p : pts) fine.local.push_back(p - m);
  const std::size_t n = fine.local.size();
  Level coarse_level;
  const bool two_levels = options.coarse_points > 0 && static_cast<std::size_t>(options.coarse_points) < n;
  if (two_levels) {
    const std::size_t cp = static_cast<std::size_t>(options.coarse_points), cs = (n + cp - 1) / cp;  // >= 2
    for (std::size_t i = 0; i < n; i += cs) coarse_level.local.push_back(fine.local[i]);
  }
  Level& coarse = two_levels ? coarse_level : fine;
  std::unique_ptr<ceres::LossFunction> robust(make_loss(options.loss));  // rho for the linearised rounds

  auto find_matches = [&](Level& lv, const State& s) {
    const std::size_t k = lv.local.size();
    lv.match.resize(k), lv.normal.resize(k), lv.dist.resize(k);
    tbb::parallel_for(std::size_t{0}, k, [&](std::size_t i) {
      const Eigen::Vector3d x = s.rot * to_eigen(lv.local[i]) + s.t;
      const auto c = field.closest(to_glm(x) + m);
      lv.match[i] = c.point - m;
      lv.normal[i] = field.face_normal(c.triangle);
      lv.dist[i] = c.distance_mm;
    });
  };
  // Mean squared match distance, each truncated at max_correspondence_mm (of the last find_matches).
  auto truncated_score = [&](const Level& lv) {
    double trunc = 0.0;
    for (double d : lv.dist) trunc += std::pow(std::min(d, options.max_correspondence_mm), 2);
    return trunc / static_cast<double>(lv.dist.size());
  };
  auto paired = [&](const Level& lv, std::size_t i) {
    return lv.dist[i] <= options.max_correspondence_mm && glm::dot(lv.normal[i], lv.normal[i]) != 0.0;
  };
  // RMS point-to-plane distance over the used pairs at state s.
  auto pair_rms = [&](const Level& lv, const State& s, int used) {
    double s2 = 0.0;
    for (std::size_t i = 0; i < lv.local.size(); ++i) {
      if (!paired(lv, i)) continue;
      const Eigen::Vector3d x = s.rot * to_eigen(lv.local[i]) + s.t;
      const double e = glm::dot(lv.normal[i], to_glm(x) - lv.match[i]);
      s2 += e * e;
    }
    return std::sqrt(s2 / used);
  };

  // The linearised solve of a round's pairs: Gauss-Newton on the robust point-to-plane cost with the
  // weights rho'(e^2) of the loss (IRLS), the rotation updated as R <- exp([w]x) R. Row of a pair:
  // d e / d(w, dt) = ((R l) x n, n). Each step is a 6x6 normal-equation solve (a trace-relative damping of
  // 1e-9 keeps the free spin of a body of revolution bounded), halved while it raises the cost.
  auto solve_linear = [&](Level& lv, State& s) {
    const std::size_t k = lv.local.size();
    auto cost = [&](const State& st) {
      const Eigen::Matrix3d r = st.rot.toRotationMatrix();
      double c = 0.0;
      for (std::size_t i = 0; i < k; ++i) {
        if (!paired(lv, i)) continue;
        const double e =
            glm::dot(lv.normal[i], to_glm(Eigen::Vector3d(r * to_eigen(lv.local[i]) + st.t)) - lv.match[i]);
        if (robust) {
          double rho[3];
          robust->Evaluate(e * e, rho);
          c += rho[0];
        } else {
          c += e * e;
        }
      }
      return c;
    };
    double current = cost(s);
    for (int iter = 0; iter < 10; ++iter) {
      const Eigen::Matrix3d r = s.rot.toRotationMatrix();
      Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      for (std::size_t i = 0; i < k; ++i) {
        if (!paired(lv, i)) continue;
        const Eigen::Vector3d rl = r * to_eigen(lv.local[i]);
        const Eigen::Vector3d nn = to_eigen(lv.normal[i]);
        const double e = nn.dot(rl + s.t - to_eigen(lv.match[i]));
        double w = 1.0;
        if (robust) {
          double rho[3];
          robust->Evaluate(e * e, rho);
          w = rho[1];
        }
        Eigen::Matrix<double, 6, 1> j;
        j << rl.cross(nn), nn;
        a.selfadjointView<Eigen::Lower>().rankUpdate(j, w);
        g += w * e * j;
      }
      a = a.selfadjointView<Eigen::Lower>();
      a.diagonal().array() += 1e-9 * std::max(a.trace(), 1.0);
      const Eigen::Matrix<double, 6, 1> step = -a.ldlt().solve(g);
      if (!step.allFinite()) break;
      double f = 1.0;
      State next;
      double c = current;
      for (int half = 0; half < 8; ++half, f *= 0.5) {
        const Eigen::Vector3d w = f * step.head<3>();
        next.rot = s.rot;
        if (w.norm() > 0.0)
          next.rot = (Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) * s.rot).normalized();
        next.t = s.t + f * step.tail<3>();
        c = cost(next);
        if (c <= current) break;
      }
      // No descent, or less than a millionth of the cost (Ceres's function tolerance): at the minimum. The
      // step is not taken, so that a pose at rest stays there (the noise of the matches would otherwise
      // walk it along a nearly flat direction, such as the spin of a round bone, round after round).
      if (!(current - c > 1e-6 * current)) break;
      s = next;
      current = c;
      if (f * step.head<3>().norm() < 1e-10 && f * step.tail<3>().norm() < 1e-8) break;
    }
  };

  // One ICP round from s on a level: match, solve, (optionally) covariance. Returns the stats of the
  // matches it used. linear: the linearised solve (the rounds); else Ceres (the final round, covariance).
  auto round = [&](Level& lv, State& s, bool linear, bool with_covariance) {
    RoundStats st;
    find_matches(lv, s);
    const std::size_t k = lv.local.size();
    int used = 0;
    for (std::size_t i = 0; i < k; ++i) used += paired(lv, i) ? 1 : 0;
    st.overlap = static_cast<double>(used) / static_cast<double>(k);
    st.score = truncated_score(lv);
    if (used < 10) {
      st.message =
          fmt::format("only {} of {} points have a match within {:.3g} mm", used, k, options.max_correspondence_mm);
      return st;
    }
    if (linear) {
      solve_linear(lv, s);
      st.rms = pair_rms(lv, s, used);
      st.ok = true;
      return st;
    }
    double quat[4] = {s.rot.x(), s.rot.y(), s.rot.z(), s.rot.w()};
    double t[3] = {s.t(0), s.t(1), s.t(2)};
    ceres::Problem problem;
    for (std::size_t i = 0; i < k; ++i) {
      if (!paired(lv, i)) continue;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointToPlane, 1, 4, 3>(
                                   new PointToPlane{lv.local[i], lv.match[i], lv.normal[i]}),
                               make_loss(options.loss), quat, t);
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
    st.rms = pair_rms(lv, s, used);
    st.ok = true;
    if (with_covariance) {
      // Residual variance from the robust weights at the solution (same pairs).
      double wsum = 0.0, wr2 = 0.0;
      for (std::size_t i = 0; i < k; ++i) {
        if (!paired(lv, i)) continue;
        const Eigen::Vector3d x = s.rot * to_eigen(lv.local[i]) + s.t;
        const double e = glm::dot(lv.normal[i], to_glm(x) - lv.match[i]);
        const double w = loss_weight(options.loss, e);
        wsum += w, wr2 += w * e * e;
      }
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
  const bool linear = options.linearised_rounds;
  auto turned_deg = [](const State& a, const State& b) { return deg(a.rot.angularDistance(b.rot)); };
  // A round that moves the pose less than the tolerances, or that returns it to where it was two rounds
  // before (the matches flipping between two sets of a staircase surface), has converged.
  // Or, with convergence_displacement_mm, that moves the points by less than that (RMS): the spin of a bone
  // that is nearly a body of revolution wanders by a degree per round without moving its surface.
  auto settled = [&](const Level& lv, const State& a, const State& b) {
    if (turned_deg(a, b) <= options.convergence_rotation_deg &&
        (b.t - a.t).norm() <= options.convergence_translation_mm)
      return true;
    if (options.convergence_displacement_mm <= 0.0) return false;
    const Eigen::Matrix3d ra = a.rot.toRotationMatrix(), rb = b.rot.toRotationMatrix();
    double s2 = 0.0;
    for (const auto& l : lv.local) s2 += ((rb - ra) * to_eigen(l) + (b.t - a.t)).squaredNorm();
    return std::sqrt(s2 / static_cast<double>(lv.local.size())) <= options.convergence_displacement_mm;
  };
  int rounds_total = 0, starts_pruned = 0;

  // The result of a final state: a last round (Ceres, all points) that refines it and gives the
  // covariance at its pairs, the transform, and the checks that it is a fit at all (converged, enough
  // overlap, RMS within the limit).
  auto finish = [&](State s, int start, int iterations, bool converged) {
    RigidRegistrationResult r;
    r.bone = options.bone;
    r.start = start;
    r.points_used = static_cast<int>(n);
    r.converged = converged;
    r.iterations = iterations;
    r.rounds_total = rounds_total;
    r.starts_pruned = starts_pruned;
    const RoundStats st = round(fine, s, false, true);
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
      throw SolverError(
          fmt::format("{} converged to a poor fit: RMS point-to-plane distance {:.3g} mm above the limit {:.3g} mm",
                      who, r.rms_mm, options.max_rms_mm));
    return r;
  };

  // Starts.
  std::vector<State> starts;
  if (!given_starts.empty()) {
    for (const RigidTransform& g : given_starts) {
      State s;
      s.rot = Eigen::Quaterniond(to_eigen(g.rotation)).normalized();
      s.t = to_eigen(g.apply(m) - m);
      starts.push_back(s);
    }
  } else {
    starts.emplace_back();
    if (options.try_principal_axes_starts) {
      const PrincipalAxes tpa = principal_axes(target_vertices);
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
  std::vector<int> start_ids(starts.size());
  std::iota(start_ids.begin(), start_ids.end(), 0);
  // Keep the starts_kept starts whose matches are closest before any solve (the principal-axes candidates
  // differ by half turns, which the truncated match distance tells apart on any bone that is not
  // symmetric).
  const std::size_t keep = static_cast<std::size_t>(options.starts_kept);
  if (starts.size() > keep) {
    std::vector<std::pair<double, std::size_t>> pre;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      find_matches(coarse, starts[k]);
      pre.emplace_back(truncated_score(coarse), k);
    }
    std::sort(pre.begin(), pre.end());
    std::vector<State> kept;
    std::vector<int> kept_ids;
    for (std::size_t k = 0; k < keep; ++k)
      kept.push_back(starts[pre[k].second]), kept_ids.push_back(static_cast<int>(pre[k].second));
    starts = kept;
    start_ids = kept_ids;
  }
  // Every kept start run to the end (all points); the lowest truncated score of the converged ones wins (a
  // bone that is nearly a body of revolution has several local minima a few rounds cannot tell apart).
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
        const RoundStats st = round(fine, s, linear, false);
        ++rounds_total;
        if (!st.ok) {
          ok = false, message = st.message;
          break;
        }
        if (settled(fine, old, s) || (it > 0 && settled(fine, older, s))) {
          converged = true, ++it;
          break;
        }
        older = old;
      }
      if (!ok) continue;
      find_matches(fine, s);
      const double trunc = truncated_score(fine);
      if ((converged && !best_converged) || (converged == best_converged && trunc < best_final))
        best_k = static_cast<int>(k), best_converged = converged, best_final = trunc, best_state = s,
        best_iterations = it;
    }
    if (best_k < 0) throw SolverError(fmt::format("{} did not converge from any start: {}", who, message));
    starts = {best_state};
    start_ids = {start_ids[static_cast<std::size_t>(best_k)]};
    if (best_converged) return finish(best_state, start_ids[0], best_iterations, true);
  }

  // Start rounds (coarse level): every start, round by round, up to start_rounds rounds each or until a
  // round moves it less than the pose tolerances; after each round the hopeless ones (start_is_hopeless
  // against the best) are dropped. The start with the lowest truncated score is continued. A single start
  // on two levels runs its first rounds on the coarse one too.
  struct Run {
    State s;
    bool alive = true, done = false;
    double score = std::numeric_limits<double>::infinity();
    int rounds = 0;
  };
  const bool start_phase = starts.size() > 1 || two_levels;
  const int pre_rounds = start_phase ? std::min(options.start_rounds, options.max_iterations) : 0;
  std::vector<Run> runs(starts.size());
  for (std::size_t k = 0; k < starts.size(); ++k) runs[k].s = starts[k];
  std::string last_message;
  for (int it = 0; it < pre_rounds; ++it) {
    bool any = false;
    for (Run& run : runs) {
      if (!run.alive || run.done) continue;
      const State old = run.s;
      const RoundStats st = round(coarse, run.s, linear, false);
      ++rounds_total;
      if (!st.ok) {
        run.alive = false, last_message = st.message;
        continue;
      }
      run.score = st.score;
      ++run.rounds;
      // Only the pose tolerances end a start's rounds early: the spin of a nearly round bone keeps
      // settling for rounds after its points stop moving (the displacement tolerance).
      if (turned_deg(old, run.s) <= options.convergence_rotation_deg &&
          (run.s.t - old.t).norm() <= options.convergence_translation_mm)
        run.done = true;
      any = any || !run.done;
    }
    double best_score = std::numeric_limits<double>::infinity();
    for (const Run& run : runs)
      if (run.alive) best_score = std::min(best_score, run.score);
    for (Run& run : runs)
      if (run.alive && start_is_hopeless(run.score, best_score, options)) run.alive = false, ++starts_pruned;
    if (!any) break;
  }
  int best = pre_rounds == 0 ? 0 : -1;
  double best_score = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < runs.size() && pre_rounds > 0; ++k)
    if (runs[k].alive && runs[k].score < best_score) best_score = runs[k].score, best = static_cast<int>(k);
  if (best < 0) throw SolverError(fmt::format("{} did not converge from any start: {}", who, last_message));

  // The chosen start continued on all points until it settles.
  State s = runs[static_cast<std::size_t>(best)].s;
  bool converged = false;
  int it = runs[static_cast<std::size_t>(best)].rounds;
  State older = s;
  for (int k = 0; it < options.max_iterations; ++it, ++k) {
    const State old = s;
    const RoundStats st = round(fine, s, linear, false);
    ++rounds_total;
    if (!st.ok) throw SolverError(fmt::format("{} failed in round {}: {}", who, it + 1, st.message));
    if (settled(fine, old, s) || (k > 0 && settled(fine, older, s))) {
      converged = true;
      ++it;
      break;
    }
    older = old;
  }
  return finish(s, start_ids[static_cast<std::size_t>(best)], it, converged);
}

}  // namespace

RigidRegistrationResult register_rigid(const std::vector<dvec3>& source, const TriMesh& target,
                                       const RigidRegistrationOptions& options,
                                       const std::optional<RigidTransform>& initial) {
  if (target.empty()) throw InvalidInputError(options.bone + ": rigid registration: the target mesh has no triangles");
  const surface::MeshDistanceField field(target);
  return register_from_starts(source, field, target.vertices, options,
                              initial ? std::vector<RigidTransform>{*initial} : std::vector<RigidTransform>{});
}

RigidRegistrationResult register_rigid(const std::vector<dvec3>& source, const surface::MeshDistanceField& target,
                                       const RigidRegistrationOptions& options, const std::vector<RigidTransform>& starts) {
  if (starts.empty()) throw ConfigError(options.bone + ": rigid registration: no start transform given");
  return register_from_starts(source, target, {}, options, starts);
}

}  // namespace ivorybill::rig