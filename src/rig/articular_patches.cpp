#include "rig/articular_patches.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::rig {
namespace {

// Uniform hash grid over a point set: cell size = the query radius, so a query visits 27 cells.
class PointGrid {
 public:
  PointGrid(const std::vector<glm::dvec3>& pts, double cell) : pts_(pts), cell_(cell) {
    for (std::size_t i = 0; i < pts.size(); ++i) cells_[key(cell_of(pts[i]))].push_back(i);
  }
  bool any_within(const glm::dvec3& p, double r) const {
    const std::array<std::int64_t, 3> c = cell_of(p);
    const double r2 = r * r;
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == cells_.end()) continue;
          for (const std::size_t i : it->second) {
            const glm::dvec3 d = pts_[i] - p;
            if (glm::dot(d, d) <= r2) return true;
          }
        }
    return false;
  }

 private:
  std::array<std::int64_t, 3> cell_of(const glm::dvec3& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x / cell_)), static_cast<std::int64_t>(std::floor(p.y / cell_)),
            static_cast<std::int64_t>(std::floor(p.z / cell_))};
  }
  static std::uint64_t key(const std::array<std::int64_t, 3>& c) {
    // 21 bits per axis: a grid of 2 million cells a side, far beyond any scan at the radii used here.
    const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFFu; };
    return u(c[0]) | (u(c[1]) << 21) | (u(c[2]) << 42);
  }
  const std::vector<glm::dvec3>& pts_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : "/") + n;
  return s;
}

// Surface points of the named bones present in the separation; `used` gets the names found.
std::vector<glm::dvec3> surface_of(const BoneSeparationResult& sep, const std::vector<std::string>& names,
                                   std::vector<std::string>& used) {
  std::vector<glm::dvec3> pts;
  for (const auto& n : names) {
    const SeparatedBone* b = sep.find(n);
    if (!b) continue;
    const std::vector<glm::dvec3> p = bone_surface_points(sep.labels, b->label);
    if (p.empty()) continue;
    used.push_back(n);
    pts.insert(pts.end(), p.begin(), p.end());
  }
  return pts;
}

// The two ends of a bone along its main axis (mm LPS).
std::array<glm::dvec3, 2> bone_ends(const SeparatedBone& b) {
  const glm::dvec3 h = 0.5 * b.length_mm * b.main_axis;
  return {b.centroid - h, b.centroid + h};
}

}  // namespace

namespace {

std::vector<glm::dvec3> surface_points_in_box(const LabelMap& labels, std::uint8_t label,
                                              const std::array<std::int64_t, 3>& lo,
                                              const std::array<std::int64_t, 3>& hi, std::vector<bool>* cut = nullptr) {
  const ImageGeometry& g = labels.geometry;
  std::vector<glm::dvec3> out;
  if (label == 0) return out;
  const std::array<std::int64_t, 3> n = g.dims;
  static constexpr std::array<std::array<int, 3>, 6> faces{
      {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}};
  for (std::int64_t k = std::max<std::int64_t>(0, lo[2]); k <= std::min(n[2] - 1, hi[2]); ++k)
    for (std::int64_t j = std::max<std::int64_t>(0, lo[1]); j <= std::min(n[1] - 1, hi[1]); ++j)
      for (std::int64_t i = std::max<std::int64_t>(0, lo[0]); i <= std::min(n[0] - 1, hi[0]); ++i) {
        if (labels.at(i, j, k) != label) continue;
        for (const auto& f : faces) {
          const std::int64_t a = i + f[0], b = j + f[1], c = k + f[2];
          const bool inside = a >= 0 && b >= 0 && c >= 0 && a < n[0] && b < n[1] && c < n[2];
          if (inside && labels.at(a, b, c) == label) continue;
          if (cut) cut->push_back(inside && labels.at(a, b, c) != 0);
          out.push_back(
              g.index_to_physical(glm::dvec3(static_cast<double>(i) + 0.5 * f[0], static_cast<double>(j) + 0.5 * f[1],
                                             static_cast<double>(k) + 0.5 * f[2])));
        }
      }
  return out;
}

}  // namespace

std::vector<glm::dvec3> bone_surface_points(const LabelMap& labels, std::uint8_t label, std::vector<bool>* cut) {
  if (cut) cut->clear();
  return surface_points_in_box(labels, label, {0, 0, 0},
                               {labels.geometry.dims[0] - 1, labels.geometry.dims[1] - 1, labels.geometry.dims[2] - 1},
                               cut);
}

std::vector<glm::dvec3> bone_surface_points(const LabelMap& labels, const SeparatedBone& bone) {
  return surface_points_in_box(labels, bone.label, bone.bbox_min, bone.bbox_max);
}

std::vector<glm::dvec3> points_near(const std::vector<glm::dvec3>& points, const std::vector<glm::dvec3>& others,
                                    double max_distance_mm) {
  if (!(max_distance_mm > 0.0))
    throw ConfigError(fmt::format("points_near: max_distance_mm is {}, must be > 0", max_distance_mm));
  std::vector<glm::dvec3> out;
  if (others.empty()) return out;
  const PointGrid grid(others, max_distance_mm);
  for (const auto& p : points)
    if (grid.any_within(p, max_distance_mm)) out.push_back(p);
  return out;
}

std::string ArticularPatchOptions::validate() const {
  if (!(contact_mm > 0.0) || !std::isfinite(contact_mm))
    return fmt::format("contact_mm is {}, must be a finite number > 0", contact_mm);
  if (!(grow_mm >= 0.0) || !std::isfinite(grow_mm))
    return fmt::format("grow_mm is {}, must be a finite number >= 0", grow_mm);
  if (!(end_radius_mm >= 0.0) || !std::isfinite(end_radius_mm))
    return fmt::format("end_radius_mm is {}, must be a finite number >= 0", end_radius_mm);
  return "";
}

ArticularPatch articular_patch(const BoneSeparationResult& separation, const std::vector<std::string>& bones,
                               const std::vector<std::string>& adjacent, const ArticularPatchOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("articular patch: " + e);
  ArticularPatch patch;
  const std::vector<glm::dvec3> own = surface_of(separation, bones, patch.bones_used);
  if (own.empty()) {
    patch.reason = join(bones) + " not found in the bone mask";
    return patch;
  }
  const std::vector<glm::dvec3> other = surface_of(separation, adjacent, patch.adjacent_used);
  if (other.empty()) {
    patch.reason = join(adjacent) + " (adjacent to " + join(bones) + ") not found in the bone mask";
    return patch;
  }
  patch.points = points_near(own, other, options.contact_mm);
  if (options.end_radius_mm > 0.0 && !patch.points.empty()) {
    double best = 1e300;
    for (const auto& a : patch.bones_used)
      for (const auto& b : patch.adjacent_used)
        for (const glm::dvec3& ea : bone_ends(*separation.find(a)))
          for (const glm::dvec3& eb : bone_ends(*separation.find(b)))
            if (glm::length(ea - eb) < best) best = glm::length(ea - eb), patch.joint_location = 0.5 * (ea + eb);
    patch.points = points_near(patch.points, {patch.joint_location}, options.end_radius_mm);
    if (patch.points.empty()) {
      patch.reason =
          fmt::format("no surface point of {} within {} mm of {} and within {} mm of the bones' ends",
                      join(patch.bones_used), options.contact_mm, join(patch.adjacent_used), options.end_radius_mm);
      return patch;
    }
  }
  if (patch.points.empty()) {
    patch.reason = fmt::format("no surface point of {} within {} mm of {}", join(patch.bones_used), options.contact_mm,
                               join(patch.adjacent_used));
    return patch;
  }
  if (options.grow_mm > 0.0) patch.points = points_near(own, patch.points, options.grow_mm);
  return patch;
}

}  // namespace ivorybill::rig
