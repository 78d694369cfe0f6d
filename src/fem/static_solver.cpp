#include "fem/static_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <Eigen/CholmodSupport>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "core/error.h"
#include "fem/neo_hookean_law.h"
#include "fem/tet4_kinematics.h"

namespace ivorybill::fem {

namespace {

using Clock = std::chrono::steady_clock;
using Sparse = Eigen::SparseMatrix<double>;
using Vector12d = Eigen::Matrix<double, 12, 1>;
using Matrix12d = Eigen::Matrix<double, 12, 12>;

void check_options(const StaticSolverOptions& o) {
  if (!(o.min_increment > 0.0) || !(o.min_increment <= o.initial_increment) || !(o.initial_increment <= 1.0) ||
      !(o.initial_increment <= o.max_increment) || !(o.max_increment <= 1.0))
    throw ConfigError(
        fmt::format("FEM solver: increments min {} <= initial {} <= max {} <= 1 (fractions of a step) are required",
                    o.min_increment, o.initial_increment, o.max_increment));
  if (o.max_iterations < 1)
    throw ConfigError(fmt::format("FEM solver: max_iterations is {}; it must be >= 1", o.max_iterations));
  if (!(o.residual_tolerance > 0.0) || !(o.correction_tolerance > 0.0))
    throw ConfigError(fmt::format("FEM solver: residual_tolerance {} and correction_tolerance {} must be > 0",
                                  o.residual_tolerance, o.correction_tolerance));
  if (!(o.time_limit_s >= 0.0))
    throw ConfigError(fmt::format("FEM solver: time_limit_s is {}; it must be >= 0 (0: none)", o.time_limit_s));
}

// The strain energy, internal forces and the free-free tangent of the model at a displacement field, with the
// sparsity pattern of the free components fixed per step and each element's 144 entries located once.
class Assembly {
 public:
  explicit Assembly(const FemModel& m) : m_(m), refs_(tet4_references(m)), material_(element_materials(m)) {}

  // free[d] is the free index of degree of freedom d (3 node + axis), or -1 when d is prescribed.
  void set_free(const std::vector<int>& free) {
    free_ = free;
    n_free_ = static_cast<int>(std::count_if(free.begin(), free.end(), [](int f) { return f >= 0; }));
    std::vector<Eigen::Triplet<double>> pattern;
    pattern.reserve(m_.tets.size() * 144);
    for (const Tet4& t : m_.tets)
      for (int a = 0; a < 12; ++a)
        for (int b = 0; b < 12; ++b) {
          const int fa = dof_free(t, a), fb = dof_free(t, b);
          if (fa >= 0 && fb >= 0 && fb <= fa) pattern.emplace_back(fa, fb, 0.0);  // the lower triangle
        }
    tangent_.resize(n_free_, n_free_);
    tangent_.setFromTriplets(pattern.begin(), pattern.end());
    tangent_.makeCompressed();
    slot_.assign(m_.tets.size() * 144, -1);
    for (std::size_t e = 0; e < m_.tets.size(); ++e)
      for (int a = 0; a < 12; ++a)
        for (int b = 0; b < 12; ++b) {
          const int fa = dof_free(m_.tets[e], a), fb = dof_free(m_.tets[e], b);
          if (fa < 0 || fb < 0 || fb > fa) continue;
          // Column fb holds rows fa in increasing order: find fa's position.
          const int* begin = tangent_.innerIndexPtr() + tangent_.outerIndexPtr()[fb];
          const int* end = tangent_.innerIndexPtr() + tangent_.outerIndexPtr()[fb + 1];
          slot_[e * 144 + static_cast<std::size_t>(a * 12 + b)] =
              static_cast<int>(std::lower_bound(begin, end, fa) - tangent_.innerIndexPtr());
        }
  }

  int free_count() const { return n_free_; }
  const Sparse& tangent() const { return tangent_; }

  // The energy (N mm), or nullopt when an element is inverted (J <= 0): the energy's domain ends there.
  // With `force` the internal force of every degree of freedom (N); with `tangent` the free-free tangent's
  // lower triangle is filled, and with `coupling` also -K_fp du_p, the free forces a prescribed change du_p
  // (per degree of freedom, 0 at free ones) makes to first order.
  std::optional<double> evaluate(const std::vector<glm::dvec3>& u, Eigen::VectorXd* force, bool tangent,
                                 const Eigen::VectorXd* du_prescribed = nullptr, Eigen::VectorXd* coupling = nullptr) {
    if (force) force->setZero(static_cast<Eigen::Index>(3 * m_.nodes.size()));
    if (tangent) std::fill(tangent_.valuePtr(), tangent_.valuePtr() + tangent_.nonZeros(), 0.0);
    if (coupling) coupling->setZero(n_free_);
    double energy = 0.0;
    for (std::size_t e = 0; e < m_.tets.size(); ++e) {
      const Tet4& t = m_.tets[e];
      const Eigen::Matrix3d F = deformation_gradient(refs_[e], t, u);
      if (!(F.determinant() > 0.0)) return std::nullopt;
      const NeoHookean& mat = *material_[e];
      const double volume = refs_[e].volume;
      energy += volume * neo_hookean_energy_density(mat, F);
      if (!force && !tangent) continue;
      // With dF_iJ / du_ak = delta_ik grad N_a,J (node a, axis k at 3 a + k): the force f_ai = V P_iJ G_aJ and
      // the stiffness K_(ai)(bk) = V A_iJkL G_aJ G_bL, contracted by hand (Eigen's general products on these
      // small fixed sizes go through its blocked kernel and its threads, several times slower).
      const Eigen::Matrix<double, 4, 3>& G = refs_[e].shape_gradient;
      if (force) {
        const Eigen::Matrix3d P = neo_hookean_first_piola(mat, F);
        const Eigen::Matrix<double, 4, 3> f = volume * G * P.transpose();  // f(a, i) = V G_aJ P_iJ
        for (int a = 0; a < 4; ++a)
          for (int i = 0; i < 3; ++i) (*force)[dof(t, 3 * a + i)] += f(a, i);
      }
      if (tangent) {
        const Matrix9d A = neo_hookean_tangent(mat, F);
        // C(i + 3 a, k + 3 L) = sum_J A(i + 3 J, k + 3 L) G_aJ, then k(ai, bk) = V sum_L C(i + 3 a, k + 3 L) G_bL.
        Eigen::Matrix<double, 12, 9> C = Eigen::Matrix<double, 12, 9>::Zero();
        for (int a = 0; a < 4; ++a)
          for (int i = 0; i < 3; ++i)
            for (int J = 0; J < 3; ++J) C.row(i + 3 * a) += G(a, J) * A.row(i + 3 * J);
        Matrix12d k;
        for (int a = 0; a < 4; ++a)
          for (int i = 0; i < 3; ++i)
            for (int b = 0; b < 4; ++b)
              for (int kk = 0; kk < 3; ++kk) {
                double sum = 0.0;
                for (int L = 0; L < 3; ++L) sum += C(i + 3 * a, kk + 3 * L) * G(b, L);
                k(3 * a + i, 3 * b + kk) = volume * sum;
              }
        const int* slot = &slot_[e * 144];
        for (int a = 0; a < 12; ++a)
          for (int b = 0; b < 12; ++b)
            if (slot[a * 12 + b] >= 0) tangent_.valuePtr()[slot[a * 12 + b]] += k(a, b);
        if (coupling && du_prescribed)
          for (int a = 0; a < 12; ++a) {
            const int fa = dof_free(t, a);
            if (fa < 0) continue;
            for (int b = 0; b < 12; ++b)
              if (dof_free(t, b) < 0) (*coupling)[fa] -= k(a, b) * (*du_prescribed)[dof(t, b)];
          }
      }
    }
    return energy;
  }

 private:
  static int dof(const Tet4& t, int local) { return 3 * t[static_cast<std::size_t>(local / 3)] + local % 3; }
  int dof_free(const Tet4& t, int local) const { return free_[static_cast<std::size_t>(dof(t, local))]; }

  const FemModel& m_;
  std::vector<Tet4Reference> refs_;
  std::vector<const NeoHookean*> material_;
  std::vector<int> free_;
  int n_free_ = 0;
  Sparse tangent_;
  std::vector<int> slot_;
};

// The Newton direction's factorisation: CHOLMOD's supernodal Cholesky of the tangent, which uses dense BLAS
// kernels on the supernodes and is several times faster than a simplicial one on 3D meshes. Where the tangent
// is not positive definite (a thin membrane compressed past buckling has negative directions), its Newton step
// need not go downhill in energy and the line search stalls: the tangent is then shifted by a multiple of its
// largest diagonal entry, growing tenfold until Cholesky succeeds (modified Newton: always a descent direction,
// converging linearly while the shift is on). Before shifting, an LDL^T of the unshifted tangent tells a
// singular tangent (a zero pivot to rounding: a rigid motion nothing prescribed stops) from an indefinite one.
class TangentFactor {
 public:
  TangentFactor() {
    // An indefinite tangent is expected and handled: CHOLMOD's own warning about it would only be noise.
    cholesky_.cholmod().print = 0;
  }
  void analyze(const Sparse& k) {
    cholesky_.analyzePattern(k);
    ldlt_analyzed_ = false;
  }
  // False when the tangent is singular.
  bool factorize(const Sparse& k) {
    shift_ = 0.0;
    cholesky_.setShift(0.0);
    cholesky_.factorize(k);
    if (cholesky_.info() == Eigen::Success) return true;
    if (!ldlt_analyzed_) ldlt_.analyzePattern(k);
    ldlt_analyzed_ = true;
    ldlt_.factorize(k);
    if (ldlt_.info() != Eigen::Success) return false;
    const Eigen::VectorXd pivots = ldlt_.vectorD().cwiseAbs();
    if (!(pivots.minCoeff() > 1e-12 * pivots.maxCoeff())) return false;
    const double largest = k.diagonal().cwiseAbs().maxCoeff();
    for (double f = 1e-8; f <= 1.0; f *= 10.0) {
      shift_ = f * largest;
      cholesky_.setShift(shift_);
      cholesky_.factorize(k);
      if (cholesky_.info() == Eigen::Success) return true;
    }
    return false;
  }
  double shift() const { return shift_; }  // 0: the exact Newton step
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const { return cholesky_.solve(b); }

 private:
  Eigen::CholmodSupernodalLLT<Sparse, Eigen::Lower> cholesky_;
  Eigen::SimplicialLDLT<Sparse, Eigen::Lower> ldlt_;
  bool ldlt_analyzed_ = false;
  double shift_ = 0.0;
};

// The value each prescribed degree of freedom reaches at the end of step k (NaN where it is free); two
// sets that prescribe one component differently are an error.
std::vector<double> prescribed_targets(const FemModel& m, const LoadStep& step) {
  std::vector<double> target(3 * m.nodes.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<const std::string*> by(target.size(), nullptr);
  for (const NodeSet& s : m.node_sets) {
    const auto it = step.displacement_mm.find(s.name);
    if (it == step.displacement_mm.end()) continue;
    const std::array<bool, 3> mask = m.components_of(s.name);
    for (std::size_t i = 0; i < s.nodes.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        if (!mask[static_cast<std::size_t>(c)]) continue;
        const std::size_t d = 3 * static_cast<std::size_t>(s.nodes[i]) + static_cast<std::size_t>(c);
        const double v = it->second[i][c];
        if (by[d] && std::abs(target[d] - v) > 1e-12 * std::max(1.0, std::abs(v)))
          throw InvalidInputError(fmt::format(
              "FEM model: step {} prescribes node {} component {} as {} mm in node set {} and {} mm in node set {}",
              step.name, s.nodes[i], "xyz"[c], target[d], *by[d], v, s.name));
        target[d] = v;
        by[d] = &s.name;
      }
  }
  return target;
}

double max_abs(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

void add(std::vector<glm::dvec3>& u, const Eigen::VectorXd& du, double scale) {
  for (std::size_t n = 0; n < u.size(); ++n)
    for (int c = 0; c < 3; ++c) u[n][c] += scale * du[static_cast<Eigen::Index>(3 * n) + c];
}

}  // namespace

StaticSolution solve_static(const FemModel& m, const StaticSolverOptions& o, const ProgressCallback& progress) {
  validate(m);
  check_options(o);
  const auto start = Clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  Assembly assembly(m);
  const std::size_t n_dofs = 3 * m.nodes.size();
  // The forces' rounding floor: an element's force sums terms of order mu h^2 that cancel at small strain, so
  // no residual is exact below a few thousand epsilons of mu h^2 (mean element size h, largest shear modulus).
  // A residual under it counts as converged whatever the reactions, which near a stress-free state vanish too.
  double mean_volume = 0.0, mu_max = 0.0;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    mean_volume += signed_volume(m, t) / static_cast<double>(m.tets.size());
  for (const NeoHookean& mat : m.materials) mu_max = std::max(mu_max, mat.shear_modulus_mpa());
  const double element_size = std::cbrt(std::max(mean_volume, 0.0));
  const double force_floor = 1e4 * std::numeric_limits<double>::epsilon() * mu_max * element_size * element_size;

  StaticSolution solution;
  std::vector<glm::dvec3> u(m.nodes.size(), glm::dvec3(0.0));
  for (std::size_t k = 0; k < m.steps.size(); ++k) {
    const LoadStep& step = m.steps[k];
    const std::vector<double> target = prescribed_targets(m, step);
    std::vector<int> free(n_dofs, -1);
    Eigen::VectorXd ramp = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_dofs));  // target - start
    int n_free = 0;
    for (std::size_t d = 0; d < n_dofs; ++d) {
      if (std::isnan(target[d]))
        free[d] = n_free++;
      else
        ramp[static_cast<Eigen::Index>(d)] = target[d] - u[d / 3][static_cast<int>(d % 3)];
    }
    assembly.set_free(free);
    const auto to_full = [&](const Eigen::VectorXd& x_free) {
      Eigen::VectorXd full = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n_dofs));
      for (std::size_t d = 0; d < n_dofs; ++d)
        if (free[d] >= 0) full[static_cast<Eigen::Index>(d)] = x_free[free[d]];
      return full;
    };
    const auto free_part = [&](const Eigen::VectorXd& full) {
      Eigen::VectorXd out(n_free);
      for (std::size_t d = 0; d < n_dofs; ++d)
        if (free[d] >= 0) out[free[d]] = full[static_cast<Eigen::Index>(d)];
      return out;
    };
    // The force the residual is measured against: the largest reaction component seen in the step so far
    // (ccx measures against the step's average force the same way), so that a state of no stress, such as the
    // end of a rigid rotation, is still judged against the forces that led there.
    double step_force = force_floor;
    const auto reaction_scale = [&](const Eigen::VectorXd& force) {
      for (std::size_t d = 0; d < n_dofs; ++d)
        if (free[d] < 0) step_force = std::max(step_force, std::abs(force[static_cast<Eigen::Index>(d)]));
      return step_force;
    };
    TangentFactor factor;
    if (n_free > 0) factor.analyze(assembly.tangent());
    const auto singular = [&] {
      return SolverError(fmt::format(
          "FEM solver: step {}: the tangent stiffness is singular; a part of the model is held by no prescribed "
          "node (check the attachments reach every piece of the mesh)",
          step.name));
    };
    // Solves K x = b; a solution that does not satisfy its own system (a near-zero pivot Cholesky passed) is
    // the same singular case.
    const auto solve = [&](const Eigen::VectorXd& b) {
      if (!factor.factorize(assembly.tangent())) throw singular();
      const Eigen::VectorXd x = factor.solve(b);
      if (!x.allFinite()) throw singular();
      if (factor.shift() == 0.0) {
        const Eigen::VectorXd check = assembly.tangent().selfadjointView<Eigen::Lower>() * x - b;
        if (check.norm() > 1e-8 * std::max(b.norm(), 1e-300)) throw singular();
      }
      return x;
    };

    StaticStepResult result;
    result.name = step.name;
    double t = 0.0, dt = o.initial_increment;
    Eigen::VectorXd force;
    while (t < 1.0 - 1e-12) {
      dt = std::min(dt, 1.0 - t);
      const Eigen::VectorXd du_p = dt * ramp;
      // The predictor: the prescribed change applied, the free components moved by the linear response
      // K_ff du_f = -(r_f + K_fp du_p) at the last converged state.
      std::vector<glm::dvec3> trial = u;
      bool converged = false;
      int iterations = 0;
      double measure = 0.0;
      int shifted = 0;
      if (n_free > 0) {
        Eigen::VectorXd coupling;
        assembly.evaluate(u, &force, true, &du_p, &coupling);
        const Eigen::VectorXd du_f = solve(coupling - free_part(force));
        add(trial, du_p + to_full(du_f), 1.0);
        if (!assembly.evaluate(trial, nullptr, false)) {  // the linear guess inverts an element: drop it
          trial = u;
          add(trial, du_p, 1.0);
        }
      } else {
        add(trial, du_p, 1.0);
      }
      const double increment_size = std::max(max_abs(du_p), 1e-300);
      // Newton: converged when the residual is small and the last correction was (the predictor counts as
      // no correction, so every increment takes at least one Newton step).
      double last_correction = std::numeric_limits<double>::infinity();
      // Whether the last correction left the energy unchanged to its rounding: on a buckled membrane, with the
      // residual already negligible, Newton's corrections can run along a mode of no stiffness (a free flap turning)
      // without ever getting small; such a state is an equilibrium, and where on that flat valley it lies the
      // forces do not tell.
      bool flat_correction = false;
      for (;;) {
        const std::optional<double> energy = assembly.evaluate(trial, &force, n_free > 0);
        if (!energy) break;  // the prescribed change alone inverts an element: cut back
        const Eigen::VectorXd r = free_part(force);
        measure = max_abs(r) / reaction_scale(force);
        if (n_free == 0 || (max_abs(r) <= o.residual_tolerance * step_force + force_floor &&
                            (last_correction <= o.correction_tolerance * increment_size || flat_correction))) {
          converged = true;
          break;
        }
        if (iterations == o.max_iterations) break;
        ++iterations;
        const Eigen::VectorXd d = -solve(r);
        const Eigen::VectorXd d_full = to_full(d);
        // Backtracking on the energy (Armijo), never into an inverted element; an energy change below its
        // rounding counts as no increase, since near the solution the energy is flat to its last digits.
        const double slope = std::min(r.dot(d), 0.0);
        double alpha = 1.0;
        std::optional<std::vector<glm::dvec3>> accepted;
        for (int halving = 0; halving < 30; ++halving, alpha *= 0.5) {
          std::vector<glm::dvec3> x = trial;
          add(x, d_full, alpha);
          const std::optional<double> e = assembly.evaluate(x, nullptr, false);
          const bool flat = e && std::abs(*e - *energy) <= 1e-12 * std::abs(*energy);
          if (e && (*e <= *energy + 1e-4 * alpha * slope || flat)) {
            accepted = std::move(x);
            flat_correction = flat;
            break;
          }
        }
        if (!accepted) break;
        trial = std::move(*accepted);
        last_correction = alpha * max_abs(d);
        shifted += factor.shift() > 0.0;
      }
      if (o.time_limit_s > 0.0 && seconds() > o.time_limit_s)
        throw SolverError(fmt::format("FEM solver: the time limit of {} s passed in step {} at {:.0f} % of it",
                                      o.time_limit_s, step.name, 100.0 * t));
      if (!converged) {
        dt *= 0.5;
        if (dt < o.min_increment)
          throw SolverError(fmt::format(
              "FEM solver: step {} does not converge at {:.1f} % of the step: the increment fell below "
              "min_increment {} with the residual at {:.3g} of the largest reaction force after {} iterations. "
              "Try splitting the step into smaller load steps (large rotations especially), a smaller "
              "min_increment, or check the mesh for crushed elements",
              step.name, 100.0 * t, o.min_increment, measure, iterations));
        continue;
      }
      u = std::move(trial);
      t += dt;
      ++result.increments;
      result.iterations += iterations;
      result.residual_ratio = measure;
      result.shifted_iterations += shifted;
      if (iterations <= 5) dt = std::min(dt * 1.5, o.max_increment);
      report_progress(progress, "solving the FEM model",
                      (static_cast<double>(k) + t) / static_cast<double>(m.steps.size()));
    }
    assembly.evaluate(u, &force, false);
    result.displacement_mm = u;
    result.reaction_force_n.assign(m.nodes.size(), glm::dvec3(0.0));
    for (std::size_t d = 0; d < n_dofs; ++d)
      if (free[d] < 0) result.reaction_force_n[d / 3][static_cast<int>(d % 3)] = force[static_cast<Eigen::Index>(d)];
    result.seconds = seconds();
    solution.steps.push_back(std::move(result));
  }
  solution.seconds = seconds();
  return solution;
}

}  // namespace ivorybill::fem
