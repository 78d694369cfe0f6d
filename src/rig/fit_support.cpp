// Helpers of the src/rig fits that are not in centre_estimate.cpp: the correlation inflation of a fit's
// covariance (fit_support.h states the model).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <Eigen/Eigenvalues>

#include "rig/fit_support.h"

namespace ivorybill::rig::detail {

double correlation_inflation(const std::vector<glm::dvec3>& points, const std::vector<double>& residuals,
                             const std::vector<double>& weights, double radius_mm) {
  const std::size_t n = points.size();
  if (!(radius_mm > 0.0) || n < 2 || residuals.size() != n || weights.size() != n) return 1.0;
  std::vector<double> u(n);
  double diag = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    u[i] = std::sqrt(std::max(0.0, weights[i])) * residuals[i];
    diag += u[i] * u[i];
  }
  if (!(diag > 0.0)) return 1.0;
  // Hash grid with cells of the radius: each point's neighbours lie in the 27 cells around it.
  auto cell = [&](const glm::dvec3& p) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(p.x / radius_mm)),
                                       static_cast<std::int64_t>(std::floor(p.y / radius_mm)),
                                       static_cast<std::int64_t>(std::floor(p.z / radius_mm))};
  };
  auto key = [](const std::array<std::int64_t, 3>& c) {
    const auto b = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFFu; };
    return b(c[0]) | (b(c[1]) << 21) | (b(c[2]) << 42);
  };
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
  for (std::size_t i = 0; i < n; ++i) grid[key(cell(points[i]))].push_back(i);
  const double r2 = radius_mm * radius_mm;
  double off = 0.0;  // sum over ordered pairs i != j within the radius
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = cell(points[i]);
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = grid.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == grid.end()) continue;
          for (const std::size_t j : it->second) {
            if (j == i) continue;
            const glm::dvec3 d = points[j] - points[i];
            if (glm::dot(d, d) <= r2) off += u[i] * u[j];
          }
        }
  }
  return std::clamp((diag + off) / diag, 1.0, static_cast<double>(n));
}

bool cluster_robust_covariance(ceres::Problem& problem, const std::vector<double*>& parameter_blocks,
                               const std::vector<glm::dvec3>& points, int rows_per_point, double cluster_mm,
                               int min_clusters, int first, int size, Eigen::MatrixXd& out, int& clusters) {
  clusters = 0;
  if (!(cluster_mm > 0.0) || points.empty() || rows_per_point < 1) return false;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = parameter_blocks;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  std::vector<double> res;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, nullptr, &res, nullptr, &crs)) return false;
  const int n = crs.num_rows, p = crs.num_cols;
  if (n != static_cast<int>(points.size()) * rows_per_point || first < 0 || first + size > p || n <= p) return false;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n, p);
  for (int r = 0; r < n; ++r)
    for (int k = crs.rows[static_cast<std::size_t>(r)]; k < crs.rows[static_cast<std::size_t>(r) + 1]; ++k)
      j(r, crs.cols[static_cast<std::size_t>(k)]) = crs.values[static_cast<std::size_t>(k)];
  std::unordered_map<std::uint64_t, int> cell_index;
  std::vector<int> cell_of(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto b = [&](double v) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / cluster_mm)) + (1 << 20)) & 0x1FFFFFu;
    };
    const std::uint64_t key = b(points[i].x) | (b(points[i].y) << 21) | (b(points[i].z) << 42);
    const auto it = cell_index.emplace(key, static_cast<int>(cell_index.size())).first;
    cell_of[i] = it->second;
  }
  clusters = static_cast<int>(cell_index.size());
  if (clusters < std::max(2, min_clusters)) return false;
  Eigen::MatrixXd scores = Eigen::MatrixXd::Zero(p, clusters);
  for (int r = 0; r < n; ++r)
    scores.col(cell_of[static_cast<std::size_t>(r / rows_per_point)]) +=
        j.row(r).transpose() * res[static_cast<std::size_t>(r)];
  const Eigen::MatrixXd a = j.transpose() * j;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a);
  const Eigen::VectorXd ev = eig.eigenvalues();
  const double cut = 1e-12 * std::max(1e-300, ev.maxCoeff());
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(p);
  for (int k = 0; k < p; ++k) inv(k) = ev(k) > cut ? 1.0 / ev(k) : 0.0;
  const Eigen::MatrixXd ainv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  const double g = clusters;
  const double correction = g / (g - 1.0) * (n - 1.0) / static_cast<double>(n - p);
  const Eigen::MatrixXd v = ainv * (scores * scores.transpose()) * ainv * correction;
  out = v.block(first, first, size, size);
  return true;
}

Eigen::MatrixXd covariance_max(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ea(a);
  const Eigen::VectorXd la = ea.eigenvalues().cwiseMax(1e-300);
  const Eigen::MatrixXd half = ea.eigenvectors() * la.cwiseSqrt().asDiagonal() * ea.eigenvectors().transpose();
  const Eigen::MatrixXd ihalf =
      ea.eigenvectors() * la.cwiseSqrt().cwiseInverse().asDiagonal() * ea.eigenvectors().transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> em(ihalf * b * ihalf);
  const Eigen::MatrixXd m =
      em.eigenvectors() * em.eigenvalues().cwiseMax(1.0).asDiagonal() * em.eigenvectors().transpose();
  const Eigen::MatrixXd out = half * m * half;
  return 0.5 * (out + out.transpose());
}

double cap_half_angle_deg(const std::vector<glm::dvec3>& points, const glm::dvec3& centre) {
  glm::dvec3 sum(0.0);
  std::vector<glm::dvec3> u;
  u.reserve(points.size());
  for (const auto& p : points) {
    const double l = glm::length(p - centre);
    if (l > 0.0) u.push_back((p - centre) / l), sum += u.back();
  }
  if (u.empty()) return 0.0;
  if (glm::length(sum) < 0.05 * static_cast<double>(u.size())) return 180.0;
  const glm::dvec3 m = glm::normalize(sum);
  std::vector<double> a;
  a.reserve(u.size());
  for (const auto& d : u) a.push_back(std::acos(std::clamp(glm::dot(d, m), -1.0, 1.0)));
  const std::size_t k = std::min(a.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(a.size())));
  std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(k), a.end());
  return deg(a[k]);
}

}  // namespace ivorybill::rig::detail
