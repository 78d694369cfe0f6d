#include "fem/pose_prediction.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "core/error.h"

namespace ivorybill::fem {
namespace {

// Points binned into cubic cells; a query searches shells of cells around its own until no unsearched cell can
// hold a nearer point.
class PointGrid {
 public:
  explicit PointGrid(const std::vector<glm::dvec3>& points) : points_(points) {
    lo_ = hi_ = points.front();
    for (const glm::dvec3& p : points) lo_ = glm::min(lo_, p), hi_ = glm::max(hi_, p);
    // About two points a cell over the box's volume (or its largest face when flat, as a membrane's fold is).
    const glm::dvec3 e = glm::max(hi_ - lo_, glm::dvec3(1e-9));
    const double n = static_cast<double>(points.size());
    cell_ = std::max(
        {std::cbrt(e.x * e.y * e.z * 2.0 / n), std::sqrt(std::max({e.x * e.y, e.y * e.z, e.x * e.z}) * 2.0 / n), 1e-6});
    for (std::size_t i = 0; i < points.size(); ++i) cells_[key(cell_of(points[i]))].push_back(i);
  }

  double nearest(const glm::dvec3& q) const {
    // Searched from the box's point nearest the query, c: for any point p in the box, (q - c).(p - c) <= 0, so
    // |q - p|^2 >= |q - c|^2 + |c - p|^2, and a point of a cell beyond shell r is at least r cells from c.
    const glm::dvec3 nearest_in_box = glm::clamp(q, lo_, hi_);
    const double outside2 = glm::dot(q - nearest_in_box, q - nearest_in_box);
    const glm::ivec3 c = cell_of(nearest_in_box), last = cell_of(hi_);
    double best = 1e300;
    for (int r = 0; r <= std::max({last.x, last.y, last.z}); ++r) {
      for (int i = std::max(0, c.x - r); i <= std::min(last.x, c.x + r); ++i)
        for (int j = std::max(0, c.y - r); j <= std::min(last.y, c.y + r); ++j)
          for (int k = std::max(0, c.z - r); k <= std::min(last.z, c.z + r); ++k) {
            if (std::max({std::abs(i - c.x), std::abs(j - c.y), std::abs(k - c.z)}) != r) continue;  // the shell only
            const auto it = cells_.find(key({i, j, k}));
            if (it == cells_.end()) continue;
            for (std::size_t p : it->second) best = std::min(best, glm::dot(points_[p] - q, points_[p] - q));
          }
      const double reach = static_cast<double>(r) * cell_;
      if (best <= outside2 + reach * reach) break;
    }
    return std::sqrt(best);
  }

 private:
  glm::ivec3 cell_of(const glm::dvec3& p) const { return glm::ivec3(glm::floor((p - lo_) / cell_)); }
  static std::int64_t key(const glm::ivec3& c) {
    return (static_cast<std::int64_t>(c.x) + (1 << 20)) << 42 | (static_cast<std::int64_t>(c.y) + (1 << 20)) << 21 |
           (static_cast<std::int64_t>(c.z) + (1 << 20));
  }
  const std::vector<glm::dvec3>& points_;
  glm::dvec3 lo_{0.0}, hi_{0.0};
  double cell_ = 1.0;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

bool finite(const glm::dvec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

}  // namespace

nlohmann::json DistanceSummary::to_json() const {
  return {{"points", points}, {"mean_mm", mean_mm}, {"median_mm", median_mm}, {"p95_mm", p95_mm}, {"max_mm", max_mm}};
}

std::vector<double> nearest_distances(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to) {
  if (to.empty()) throw InvalidInputError("nearest distances: there are no points to measure to");
  for (std::size_t i = 0; i < to.size(); ++i)
    if (!finite(to[i])) throw InvalidInputError(fmt::format("nearest distances: target point {} is not finite", i));
  for (std::size_t i = 0; i < from.size(); ++i)
    if (!finite(from[i])) throw InvalidInputError(fmt::format("nearest distances: point {} is not finite", i));
  const PointGrid grid(to);
  std::vector<double> d(from.size());
  for (std::size_t i = 0; i < from.size(); ++i) d[i] = grid.nearest(from[i]);
  return d;
}

DistanceSummary summarise_distances(std::vector<double> d) {
  DistanceSummary s;
  s.points = d.size();
  if (d.empty()) return s;
  std::sort(d.begin(), d.end());
  for (double x : d) s.mean_mm += x / static_cast<double>(d.size());
  const auto at = [&](double q) {
    return d[static_cast<std::size_t>(std::lround(q * static_cast<double>(d.size() - 1)))];
  };
  s.median_mm = at(0.5);
  s.p95_mm = at(0.95);
  s.max_mm = d.back();
  return s;
}

std::vector<glm::dvec3> rigidly_carried_nodes(const FemModel& model, const LoadStep& step) {
  std::vector<glm::dvec3> from, to;
  for (const auto& [name, u] : step.displacement_mm) {
    // A plain reference to capture: clang 14 cannot capture a structured binding in a lambda.
    const std::string& set_name = name;
    const auto set = std::find_if(model.node_sets.begin(), model.node_sets.end(),
                                  [&](const NodeSet& s) { return s.name == set_name; });
    if (set == model.node_sets.end() || set->nodes.size() != u.size())
      throw InvalidInputError(
          fmt::format("rigid carry: step {} names node set {}, which the model lacks or sizes "
                      "differently",
                      step.name, name));
    for (std::size_t k = 0; k < u.size(); ++k) {
      from.push_back(model.nodes[static_cast<std::size_t>(set->nodes[k])]);
      to.push_back(from.back() + u[k]);
    }
  }
  if (from.size() < 3)
    throw InvalidInputError(fmt::format("rigid carry: step {} prescribes {} nodes; a rigid motion needs three at least",
                                        step.name, from.size()));
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (std::size_t k = 0; k < from.size(); ++k) {
    a.col(static_cast<Eigen::Index>(k)) = Eigen::Vector3d(from[k].x, from[k].y, from[k].z);
    b.col(static_cast<Eigen::Index>(k)) = Eigen::Vector3d(to[k].x, to[k].y, to[k].z);
  }
  // Collinear points leave the rotation about their line free.
  const Eigen::Matrix3Xd centred = a.colwise() - a.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> spread(centred);
  if (spread.singularValues()(1) <= 1e-9 * std::max(1.0, spread.singularValues()(0)))
    throw InvalidInputError(fmt::format("rigid carry: the nodes step {} prescribes are collinear", step.name));
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, false);
  std::vector<glm::dvec3> carried;
  carried.reserve(model.nodes.size());
  for (const glm::dvec3& x : model.nodes) {
    const Eigen::Vector3d y = t.topLeftCorner<3, 3>() * Eigen::Vector3d(x.x, x.y, x.z) + t.topRightCorner<3, 1>();
    carried.emplace_back(y.x(), y.y(), y.z());
  }
  return carried;
}

}  // namespace ivorybill::fem
