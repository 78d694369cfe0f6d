#include "rig/rigid_registration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <utility>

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

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// s moved by the step (w, dt): R <- exp([w]x) R, t <- t + dt.
State stepped(const State& s, const Vector6& step) {
  State next;
  const Eigen::Vector3d w = step.head<3>();
  next.rot = s.rot;
  if (w.norm() > 0.0) next.rot = (Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized())) * s.rot).normalized();
  next.t = s.t + step.tail<3>();
  return next;
}

// One residual r of weight w into the normal equations (lower triangle of a, and g): its row
// d r / d(w, dt) = ((R l) x n, n), with R l the turned point and n the residual's unit direction.
void add_row(Matrix6& a, Vector6& g, const Eigen::Vector3d& rl, const Eigen::Vector3d& n, double r, double w) {
  Vector6 j;
  j << rl.cross(n), n;
  a.selfadjointView<Eigen::Lower>().rankUpdate(j, w);
  g += w * r * j;
}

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

// The checks of the input before any work: options, enough points, all finite.
void check_registration_input(const std::vector<dvec3>& source, const RigidRegistrationOptions& options,
                              const std::string& who) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("rigid registration: " + e);
  if (source.size() < 10)
    throw InvalidInputError(fmt::format("{}: {} source points, at least 10 needed", who, source.size()));
  for (const auto& p : source)
    if (!std::isfinite(p.x + p.y + p.z)) throw InvalidInputError(who + ": a source point is not finite");
}

double turned_deg(const State& a, const State& b) { return deg(a.rot.angularDistance(b.rot)); }

// The starts with their numbers (0: the initial transform or the identity; 1-4: principal-axes alignments).
struct Starts {
  std::vector<State> states;
  std::vector<int> ids;
};

// Where the rounds of one start stopped: ok false when a round failed (message says why).
struct Settling {
  bool ok = true, converged = false;
  int iterations = 0;
  std::string message;
};

// One start during the start rounds.
struct Run {
  State s;
  bool alive = true, done = false;
  double score = std::numeric_limits<double>::infinity();
  int rounds = 0;
};

// The ICP of one bone's points against a distance field: the points at two resolutions, the rounds on
// them, and the phases that choose a start and run it to convergence.
class Registration {
 public:
  Registration(const std::vector<dvec3>& source, const surface::MeshDistanceField& field,
               const RigidRegistrationOptions& options, std::string who);

  // The registration from the given starts, or, when there are none, from the identity and the
  // principal-axes alignments with target_vertices.
  RigidRegistrationResult run(const std::vector<dvec3>& target_vertices, const std::vector<RigidTransform>& given);

 private:
  Level& coarse() { return two_levels_ ? coarse_level_ : fine_; }

  void find_matches(Level& lv, const State& s) const;
  double truncated_score(const Level& lv) const;
  bool paired(const Level& lv, std::size_t i) const;
  double pair_rms(const Level& lv, const State& s, int used) const;
  std::pair<double, double> robust(double e2) const;
  double robust_cost(const Level& lv, const State& s) const;
  Vector6 gauss_newton_step(const Level& lv, const State& s) const;
  void solve_linear(const Level& lv, State& s) const;
  void solve_ceres(const Level& lv, State& s, int used, bool with_covariance, RoundStats& st) const;
  double residual_variance(const Level& lv, const State& s) const;
  RoundStats round(Level& lv, State& s, bool linear, bool with_covariance);
  bool settled(const Level& lv, const State& a, const State& b) const;
  double field_cost(Level& lv, const State& s) const;
  void polish(State& s);

  Starts initial_starts(const std::vector<dvec3>& target_vertices, const std::vector<RigidTransform>& given) const;
  void keep_closest_starts(Starts& starts);
  std::optional<RigidRegistrationResult> converge_every_start(Starts& starts);
  std::size_t run_start_rounds(std::vector<Run>& runs, int pre_rounds);
  Settling settle(State& s, int iterations);
  RigidRegistrationResult finish(State s, int start, int iterations, bool converged);
  void check_fit(const RigidRegistrationResult& r) const;

  const Stopwatch clock_;
  const surface::MeshDistanceField& field_;
  const RigidRegistrationOptions& options_;
  const std::string who_;
  PrincipalAxes spa_;  // of the points used
  dvec3 m_{0.0};       // their centroid: the levels' points are relative to it
  // The points and the buffers of their matches, at two resolutions: all points (fine) and an evenly
  // strided subset for the start rounds (coarse; the fine level itself when coarse_points is 0 or not
  // below the number of points).
  Level fine_, coarse_level_;
  bool two_levels_ = false;
  std::unique_ptr<ceres::LossFunction> robust_;  // rho for the linearised rounds
  int rounds_total_ = 0, starts_pruned_ = 0;
};

Registration::Registration(const std::vector<dvec3>& source, const surface::MeshDistanceField& field,
                           const RigidRegistrationOptions& options, std::string who)
    : field_(field), options_(options), who_(std::move(who)), robust_(make_loss(options.loss)) {
  const std::size_t stride = std::max<std::size_t>(1, source.size() / static_cast<std::size_t>(options.max_points));
  std::vector<dvec3> pts;
  for (std::size_t i = 0; i < source.size(); i += stride) pts.push_back(source[i]);
  spa_ = principal_axes(pts);
  m_ = to_glm(spa_.mean);
  for (const auto& p : pts) fine_.local.push_back(p - m_);
  const std::size_t n = fine_.local.size();
  two_levels_ = options.coarse_points > 0 && static_cast<std::size_t>(options.coarse_points) < n;
  if (two_levels_) {
    const std::size_t cp = static_cast<std::size_t>(options.coarse_points), cs = (n + cp - 1) / cp;  // >= 2
    for (std::size_t i = 0; i < n; i += cs) coarse_level_.local.push_back(fine_.local[i]);
  }
}

void Registration::find_matches(Level& lv, const State& s) const {
  const std::size_t k = lv.local.size();
  lv.match.resize(k), lv.normal.resize(k), lv.dist.resize(k);
  tbb::parallel_for(std::size_t{0}, k, [&](std::size_t i) {
    const Eigen::Vector3d x = s.rot * to_eigen(lv.local[i]) + s.t;
    const auto c = field_.closest(to_glm(x) + m_);
    lv.match[i] = c.point - m_;
    lv.normal[i] = field_.face_normal(c.triangle);
    lv.dist[i] = c.distance_mm;
  });
}

// Mean squared match distance, each truncated at max_correspondence_mm (of the last find_matches).
double Registration::truncated_score(const Level& lv) const {
  double trunc = 0.0;
  for (double d : lv.dist) trunc += std::pow(std::min(d, options_.max_correspondence_mm), 2);
  return trunc / static_cast<double>(lv.dist.size());
}

bool Registration::paired(const Level& lv, std::size_t i) const {
  return lv.dist[i] <= options_.max_correspondence_mm && glm::dot(lv.normal[i], lv.normal[i]) != 0.0;
}

// RMS point-to-plane distance over the used pairs at state s.
double Registration::pair_rms(const Level& lv, const State& s, int used) const {
  double s2 = 0.0;
  for (std::size_t i = 0; i < lv.local.size(); ++i) {
    if (!paired(lv, i)) continue;
    const Eigen::Vector3d x = s.rot * to_eigen(lv.local[i]) + s.t;
    const double e = glm::dot(lv.normal[i], to_glm(x) - lv.match[i]);
    s2 += e * e;
  }
  return std::sqrt(s2 / used);
}

// rho(e2) and rho'(e2) of the robust loss (e2 and 1 without one).
std::pair<double, double> Registration::robust(double e2) const {
  if (!robust_) return {e2, 1.0};
  double rho[3];
  robust_->Evaluate(e2, rho);
  return {rho[0], rho[1]};
}

// The robust point-to-plane cost of the level's pairs at state s: the sum of rho(e^2).
double Registration::robust_cost(const Level& lv, const State& s) const {
  const Eigen::Matrix3d r = s.rot.toRotationMatrix();
  double c = 0.0;
  for (std::size_t i = 0; i < lv.local.size(); ++i) {
    if (!paired(lv, i)) continue;
    const double e = glm::dot(lv.normal[i], to_glm(Eigen::Vector3d(r * to_eigen(lv.local[i]) + s.t)) - lv.match[i]);
    c += robust(e * e).first;
  }
  return c;
}

// The Gauss-Newton step (w, dt) from s on the pairs, weighted by rho'(e^2) (IRLS). Row of a pair:
// d e / d(w, dt) = ((R l) x n, n). A trace-relative damping of 1e-9 keeps the free spin of a body of
// revolution bounded.
Vector6 Registration::gauss_newton_step(const Level& lv, const State& s) const {
  const Eigen::Matrix3d r = s.rot.toRotationMatrix();
  Matrix6 a = Matrix6::Zero();
  Vector6 g = Vector6::Zero();
  for (std::size_t i = 0; i < lv.local.size(); ++i) {
    if (!paired(lv, i)) continue;
    const Eigen::Vector3d rl = r * to_eigen(lv.local[i]);
    const Eigen::Vector3d nn = to_eigen(lv.normal[i]);
    const double e = nn.dot(rl + s.t - to_eigen(lv.match[i]));
    add_row(a, g, rl, nn, e, robust(e * e).second);
  }
  a = a.selfadjointView<Eigen::Lower>();
  a.diagonal().array() += 1e-9 * std::max(a.trace(), 1.0);
  return -a.ldlt().solve(g);
}

// The linearised solve of a round's pairs: Gauss-Newton steps on the robust point-to-plane cost, the
// rotation updated as R <- exp([w]x) R, each step halved while it raises the cost.
void Registration::solve_linear(const Level& lv, State& s) const {
  double current = robust_cost(lv, s);
  for (int iter = 0; iter < 10; ++iter) {
    const Vector6 step = gauss_newton_step(lv, s);
    if (!step.allFinite()) break;
    double f = 1.0;
    State next;
    double c = current;
    for (int half = 0; half < 8; ++half, f *= 0.5) {
      next = stepped(s, f * step);
      c = robust_cost(lv, next);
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
}

// Residual variance from the robust weights at s (the pairs of the last find_matches), 6 unknowns.
double Registration::residual_variance(const Level& lv, const State& s) const {
  double wsum = 0.0, wr2 = 0.0;
  for (std::size_t i = 0; i < lv.local.size(); ++i) {
    if (!paired(lv, i)) continue;
    const Eigen::Vector3d x = s.rot * to_eigen(lv.local[i]) + s.t;
    const double e = glm::dot(lv.normal[i], to_glm(x) - lv.match[i]);
    const double w = loss_weight(options_.loss, e);
    wsum += w, wr2 += w * e * e;
  }
  return wsum > 6.0 ? wr2 / (wsum - 6.0) : 0.0;
}

// The Ceres solve of a round's pairs (rotation as a unit quaternion), and with_covariance the pose's
// sds from its covariance. Sets st.ok, st.rms (or st.message) and the sds.
void Registration::solve_ceres(const Level& lv, State& s, int used, bool with_covariance, RoundStats& st) const {
  double quat[4] = {s.rot.x(), s.rot.y(), s.rot.z(), s.rot.w()};
  double t[3] = {s.t(0), s.t(1), s.t(2)};
  ceres::Problem problem;
  for (std::size_t i = 0; i < lv.local.size(); ++i) {
    if (!paired(lv, i)) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointToPlane, 1, 4, 3>(
                                 new PointToPlane{lv.local[i], lv.match[i], lv.normal[i]}),
                             make_loss(options_.loss), quat, t);
  }
  problem.SetManifold(quat, new ceres::EigenQuaternionManifold());
  const ceres::Solver::Options so = small_problem_options(10);  // 6 unknowns
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    st.message = "the Ceres solve failed: " + summary.message;
    return;
  }
  s.rot = Eigen::Quaterniond(quat[3], quat[0], quat[1], quat[2]).normalized();
  s.t = Eigen::Vector3d(t[0], t[1], t[2]);
  st.rms = pair_rms(lv, s, used);
  st.ok = true;
  if (!with_covariance) return;
  const double variance = residual_variance(lv, s);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;  // a bone of revolution leaves its spin free; report it as a large sd
  ceres::Covariance cov(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {{quat, quat}, {t, t}};
  if (!cov.Compute(blocks, &problem)) {
    st.rotation_sd_deg = st.translation_sd_mm = std::numeric_limits<double>::infinity();
    return;
  }
  double qc[9], tc[9];
  cov.GetCovarianceBlockInTangentSpace(quat, quat, qc);
  cov.GetCovarianceBlock(t, t, tc);
  // The quaternion manifold's tangent vector is half the rotation vector.
  st.rotation_sd_deg = deg(2.0 * std::sqrt(std::max(0.0, variance * eigenvalues(from_row_major(qc))(2))));
  st.translation_sd_mm = std::sqrt(std::max(0.0, variance * eigenvalues(from_row_major(tc))(2)));
}

// One ICP round from s on a level: match, solve, (optionally) covariance. Returns the stats of the
// matches it used. linear: the linearised solve (the rounds); else Ceres (the final round, covariance).
RoundStats Registration::round(Level& lv, State& s, bool linear, bool with_covariance) {
  RoundStats st;
  find_matches(lv, s);
  const std::size_t k = lv.local.size();
  int used = 0;
  for (std::size_t i = 0; i < k; ++i) used += paired(lv, i) ? 1 : 0;
  st.overlap = static_cast<double>(used) / static_cast<double>(k);
  st.score = truncated_score(lv);
  if (used < 10) {
    st.message =
        fmt::format("only {} of {} points have a match within {:.3g} mm", used, k, options_.max_correspondence_mm);
    return st;
  }
  if (!linear) {
    solve_ceres(lv, s, used, with_covariance, st);
    return st;
  }
  solve_linear(lv, s);
  st.rms = pair_rms(lv, s, used);
  st.ok = true;
  return st;
}

// The robust cost of the level's points on the distance field itself at s: the sum of rho(min(d, cap)^2), d
// each point's distance to the surface, cap max_correspondence_mm. Unlike a round's pairs it has no matches
// fixed between solves, so it is a continuous function of the pose. Leaves the level's matches at s.
double Registration::field_cost(Level& lv, const State& s) const {
  find_matches(lv, s);
  const double cap = options_.max_correspondence_mm;
  double c = 0.0;
  for (double d : lv.dist) c += robust(std::pow(std::min(d, cap), 2)).first;
  return c;
}

// Levenberg-Marquardt on field_cost from s until it stops decreasing. The rounds stop where a round moves the
// points less than the tolerances; in a flat valley of the cost (a long bone's slide along its shaft, a nearly
// round bone's spin) that is wherever the rounds' path reached, and it hangs on the last bits of the start (a
// pivot moved by 1e-12 mm turned a humerus by up to 5 degrees). The valley's minimum does not. Each step's rows are the
// point-to-point distances to the closest surface points: d(d)/d(w, dt) = ((R l) x u, u), u the unit vector
// from the closest point to the moved point.
void Registration::polish(State& s) {
  Level& lv = fine_;
  const double cap = options_.max_correspondence_mm;
  double cost = field_cost(lv, s);
  double lambda = 1e-3;
  for (int iter = 0; iter < 100; ++iter) {
    const Eigen::Matrix3d r = s.rot.toRotationMatrix();
    Matrix6 a = Matrix6::Zero();
    Vector6 g = Vector6::Zero();
    for (std::size_t i = 0; i < lv.local.size(); ++i) {
      const double d = lv.dist[i];
      if (!(d < cap)) continue;  // capped: no gradient
      const Eigen::Vector3d rl = r * to_eigen(lv.local[i]);
      const Eigen::Vector3d u = rl + s.t - to_eigen(lv.match[i]);
      add_row(a, g, rl, d > 1e-9 ? Eigen::Vector3d(u / u.norm()) : to_eigen(lv.normal[i]), d, robust(d * d).second);
    }
    a = a.selfadjointView<Eigen::Lower>();
    bool accepted = false;
    double next_cost = cost;
    State next;
    Vector6 step;
    for (int tries = 0; tries < 12 && !accepted; ++tries, lambda *= 4.0) {
      Matrix6 damped = a;
      damped.diagonal() += lambda * a.diagonal() + Vector6::Constant(1e-12 * a.trace());
      step = -damped.ldlt().solve(g);
      if (!step.allFinite()) break;
      next = stepped(s, step);
      next_cost = field_cost(lv, next);
      accepted = next_cost < cost;
    }
    if (!accepted) break;
    const double gain = cost - next_cost;
    s = next, cost = next_cost, lambda = std::max(lambda / 16.0, 1e-9);
    if (gain <= 1e-12 * cost || (step.head<3>().norm() < 1e-9 && step.tail<3>().norm() < 1e-9)) break;
  }
  find_matches(lv, s);
}

// A round that moves the pose less than the tolerances, or that returns it to where it was two rounds
// before (the matches flipping between two sets of a staircase surface), has converged.
// Or, with convergence_displacement_mm, that moves the points by less than that (RMS): the spin of a bone
// that is nearly a body of revolution wanders by a degree per round without moving its surface.
bool Registration::settled(const Level& lv, const State& a, const State& b) const {
  if (turned_deg(a, b) <= options_.convergence_rotation_deg &&
      (b.t - a.t).norm() <= options_.convergence_translation_mm)
    return true;
  if (options_.convergence_displacement_mm <= 0.0) return false;
  const Eigen::Matrix3d ra = a.rot.toRotationMatrix(), rb = b.rot.toRotationMatrix();
  double s2 = 0.0;
  for (const auto& l : lv.local) s2 += ((rb - ra) * to_eigen(l) + (b.t - a.t)).squaredNorm();
  return std::sqrt(s2 / static_cast<double>(lv.local.size())) <= options_.convergence_displacement_mm;
}

// The caller's starts, or the identity and (try_principal_axes_starts) the four proper alignments of
// the source's and the target's principal axes.
Starts Registration::initial_starts(const std::vector<dvec3>& target_vertices,
                                    const std::vector<RigidTransform>& given) const {
  Starts starts;
  if (!given.empty()) {
    for (const RigidTransform& g : given) {
      State s;
      s.rot = Eigen::Quaterniond(to_eigen(g.rotation)).normalized();
      s.t = to_eigen(g.apply(m_) - m_);
      starts.states.push_back(s);
    }
  } else {
    starts.states.emplace_back();
    if (options_.try_principal_axes_starts) {
      const PrincipalAxes tpa = principal_axes(target_vertices);
      Eigen::Matrix3d fs = spa_.axes, ft = tpa.axes;
      if (fs.determinant() < 0) fs.col(0) = -fs.col(0);
      if (ft.determinant() < 0) ft.col(0) = -ft.col(0);
      for (const Eigen::Vector3d& sgn : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                         Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)}) {
        State s;
        s.rot = Eigen::Quaterniond(Eigen::Matrix3d(ft * sgn.asDiagonal() * fs.transpose())).normalized();
        s.t = tpa.mean - spa_.mean;
        starts.states.push_back(s);
      }
    }
  }
  starts.ids.resize(starts.states.size());
  std::iota(starts.ids.begin(), starts.ids.end(), 0);
  return starts;
}

// Keeps the starts_kept starts whose matches are closest before any solve (the principal-axes candidates
// differ by half turns, which the truncated match distance tells apart on any bone that is not
// symmetric).
void Registration::keep_closest_starts(Starts& starts) {
  const std::size_t keep = static_cast<std::size_t>(options_.starts_kept);
  if (starts.states.size() <= keep) return;
  std::vector<std::pair<double, std::size_t>> pre;
  for (std::size_t k = 0; k < starts.states.size(); ++k) {
    find_matches(coarse(), starts.states[k]);
    pre.emplace_back(truncated_score(coarse()), k);
  }
  std::sort(pre.begin(), pre.end());
  Starts kept;
  for (std::size_t k = 0; k < keep; ++k)
    kept.states.push_back(starts.states[pre[k].second]), kept.ids.push_back(static_cast<int>(pre[k].second));
  starts = kept;
}

// Rounds on all points from s, counted on from `iterations`, until one settles or max_iterations
// rounds have run.
Settling Registration::settle(State& s, int iterations) {
  Settling out;
  out.iterations = iterations;
  State older = s;
  for (int k = 0; out.iterations < options_.max_iterations; ++out.iterations, ++k) {
    const State old = s;
    const RoundStats st = round(fine_, s, options_.linearised_rounds, false);
    ++rounds_total_;
    if (!st.ok) {
      out.ok = false, out.message = st.message;
      return out;
    }
    if (settled(fine_, old, s) || (k > 0 && settled(fine_, older, s))) {
      out.converged = true, ++out.iterations;
      return out;
    }
    older = old;
  }
  return out;
}

// Every start run to the end (all points); the lowest truncated score of the converged ones wins (a
// bone that is nearly a body of revolution has several local minima a few rounds cannot tell apart).
// The result when the winner converged; else the winner is left as the only start.
std::optional<RigidRegistrationResult> Registration::converge_every_start(Starts& starts) {
  int best_k = -1;
  bool best_converged = false;
  double best_final = std::numeric_limits<double>::infinity();
  State best_state;
  int best_iterations = 0;
  std::string message;
  for (std::size_t k = 0; k < starts.states.size(); ++k) {
    State s = starts.states[k];
    const Settling run = settle(s, 0);
    if (!run.ok) {
      message = run.message;
      continue;
    }
    if (options_.polish_on_field) polish(s);
    const double trunc =
        options_.polish_on_field ? field_cost(fine_, s) : (find_matches(fine_, s), truncated_score(fine_));
    if ((run.converged && !best_converged) || (run.converged == best_converged && trunc < best_final))
      best_k = static_cast<int>(k), best_converged = run.converged, best_final = trunc, best_state = s,
      best_iterations = run.iterations;
  }
  if (best_k < 0) throw SolverError(fmt::format("{} did not converge from any start: {}", who_, message));
  starts.states = {best_state};
  starts.ids = {starts.ids[static_cast<std::size_t>(best_k)]};
  if (best_converged) return finish(best_state, starts.ids[0], best_iterations, true);
  return std::nullopt;
}

// Start rounds (coarse level): every run, round by round, up to start_rounds rounds each or until a round
// moves it less than the pose tolerances; after each round the hopeless ones (start_is_hopeless against
// the best) are dropped. Returns the run with the lowest truncated score (the first when no start rounds
// are run).
std::size_t Registration::run_start_rounds(std::vector<Run>& runs, int pre_rounds) {
  std::string last_message;
  for (int it = 0; it < pre_rounds; ++it) {
    bool any = false;
    for (Run& run : runs) {
      if (!run.alive || run.done) continue;
      const State old = run.s;
      const RoundStats st = round(coarse(), run.s, options_.linearised_rounds, false);
      ++rounds_total_;
      if (!st.ok) {
        run.alive = false, last_message = st.message;
        continue;
      }
      run.score = st.score;
      ++run.rounds;
      // Only the pose tolerances end a start's rounds early: the spin of a nearly round bone keeps
      // settling for rounds after its points stop moving (the displacement tolerance).
      if (turned_deg(old, run.s) <= options_.convergence_rotation_deg &&
          (run.s.t - old.t).norm() <= options_.convergence_translation_mm)
        run.done = true;
      any = any || !run.done;
    }
    double best_score = std::numeric_limits<double>::infinity();
    for (const Run& run : runs)
      if (run.alive) best_score = std::min(best_score, run.score);
    for (Run& run : runs)
      if (run.alive && start_is_hopeless(run.score, best_score, options_)) run.alive = false, ++starts_pruned_;
    if (!any) break;
  }
  int best = pre_rounds == 0 ? 0 : -1;
  double best_score = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < runs.size() && pre_rounds > 0; ++k)
    if (runs[k].alive && runs[k].score < best_score) best_score = runs[k].score, best = static_cast<int>(k);
  if (best < 0) throw SolverError(fmt::format("{} did not converge from any start: {}", who_, last_message));
  return static_cast<std::size_t>(best);
}

// The result of a final state: a last round (Ceres, all points) that refines it and gives the
// covariance at its pairs, the transform, and the checks that it is a fit at all.
RigidRegistrationResult Registration::finish(State s, int start, int iterations, bool converged) {
  RigidRegistrationResult r;
  r.bone = options_.bone;
  r.start = start;
  r.points_used = static_cast<int>(fine_.local.size());
  r.converged = converged;
  r.iterations = iterations;
  r.rounds_total = rounds_total_;
  r.starts_pruned = starts_pruned_;
  if (options_.polish_on_field) polish(s);
  const RoundStats st = round(fine_, s, false, true);
  if (!st.ok) throw SolverError(fmt::format("{} failed in the final round: {}", who_, st.message));
  r.rms_mm = st.rms;
  r.overlap_fraction = st.overlap;
  r.rotation_sd_deg = st.rotation_sd_deg;
  r.translation_sd_mm = st.translation_sd_mm;
  const Eigen::Matrix3d rm = s.rot.toRotationMatrix();
  r.transform.rotation = to_glm_mat(rm);
  r.transform.translation = to_glm(Eigen::Vector3d(to_eigen(m_) + s.t - rm * to_eigen(m_)));
  r.rotation_deg = rotation_angle_deg(r.transform.rotation);
  r.solve_ms = clock_.ms();
  check_fit(r);
  return r;
}

// SolverError unless the result is a fit: converged, enough overlap, RMS within the limit.
void Registration::check_fit(const RigidRegistrationResult& r) const {
  if (!r.converged)
    throw SolverError(
        fmt::format("{} did not converge in {} rounds (last round still moved; RMS {:.3g} mm, overlap "
                    "{:.0f} %)",
                    who_, options_.max_iterations, r.rms_mm, 100.0 * r.overlap_fraction));
  if (r.overlap_fraction < options_.min_overlap_fraction)
    throw SolverError(fmt::format(
        "{} converged to a poor fit: only {:.0f} % of the points lie within {:.3g} mm of the "
        "target surface, at least {:.0f} % needed",
        who_, 100.0 * r.overlap_fraction, options_.max_correspondence_mm, 100.0 * options_.min_overlap_fraction));
  if (r.rms_mm > options_.max_rms_mm)
    throw SolverError(
        fmt::format("{} converged to a poor fit: RMS point-to-plane distance {:.3g} mm above the limit {:.3g} mm", who_,
                    r.rms_mm, options_.max_rms_mm));
}

RigidRegistrationResult Registration::run(const std::vector<dvec3>& target_vertices,
                                          const std::vector<RigidTransform>& given) {
  Starts starts = initial_starts(target_vertices, given);
  keep_closest_starts(starts);
  if (options_.converge_every_start && starts.states.size() > 1) {
    if (std::optional<RigidRegistrationResult> r = converge_every_start(starts)) return *r;
  }

  // Several starts, or a single one on two levels, first run their start rounds on the coarse level.
  const bool start_phase = starts.states.size() > 1 || two_levels_;
  const int pre_rounds = start_phase ? std::min(options_.start_rounds, options_.max_iterations) : 0;
  std::vector<Run> runs(starts.states.size());
  for (std::size_t k = 0; k < starts.states.size(); ++k) runs[k].s = starts.states[k];
  const std::size_t best = run_start_rounds(runs, pre_rounds);

  // The chosen start continued on all points until it settles.
  State s = runs[best].s;
  const Settling end = settle(s, runs[best].rounds);
  if (!end.ok) throw SolverError(fmt::format("{} failed in round {}: {}", who_, end.iterations + 1, end.message));
  return finish(s, starts.ids[best], end.iterations, end.converged);
}

RigidRegistrationResult register_from_starts(const std::vector<dvec3>& source, const surface::MeshDistanceField& field,
                                             const std::vector<dvec3>& target_vertices,
                                             const RigidRegistrationOptions& options,
                                             const std::vector<RigidTransform>& given_starts) {
  const std::string who = options.bone + ": rigid registration";
  check_registration_input(source, options, who);
  return Registration(source, field, options, who).run(target_vertices, given_starts);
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
                                       const RigidRegistrationOptions& options,
                                       const std::vector<RigidTransform>& starts) {
  if (starts.empty()) throw ConfigError(options.bone + ": rigid registration: no start transform given");
  return register_from_starts(source, target, {}, options, starts);
}

}  // namespace ivorybill::rig