#include "motion/skin_bones.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "core/error.h"
#include "motion/bone_attachment.h"

namespace ivorybill::motion {

namespace {

constexpr double kMinLengthMm = 1.0e-6;  // shorter segments are points, not bones
constexpr double kSameMm = 1.0e-6;       // coincident centres (the rig copies centres exactly)
const double kOnRayCos = std::cos(1.0 * 3.14159265358979323846 / 180.0);  // "on the X ray": within 1 degree

struct JointGeometry {
  std::string name;
  int parent = -1;
  glm::dvec3 centre{0.0};
  glm::dvec3 x{1.0, 0.0, 0.0};
  std::optional<glm::dvec3> end;
  int end_joint = -1;  // the joint whose centre is the end, when there is one
  bool rigid = false;  // moves exactly with its parent
  std::string no_bone_reason;
};

bool finite(const glm::dvec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// Along X as far as the farthest child reaches along X; the end is that child's centre when it lies on the ray.
void end_at_farthest_child(std::vector<JointGeometry>& all, std::size_t j) {
  JointGeometry& g = all[j];
  double reach = 0.0;
  int farthest = -1;
  for (std::size_t c = 0; c < all.size(); ++c) {
    if (all[c].parent != static_cast<int>(j)) continue;
    const double along = glm::dot(all[c].centre - g.centre, g.x);
    if (along > reach) reach = along, farthest = static_cast<int>(c);
  }
  if (farthest < 0 || reach < kMinLengthMm) {
    g.no_bone_reason = "no child lies ahead of it along its X";
    return;
  }
  const glm::dvec3 to = all[farthest].centre - g.centre;
  if (reach >= kOnRayCos * glm::length(to)) {
    g.end = all[farthest].centre;
    g.end_joint = farthest;
  } else {
    g.end = g.centre + reach * g.x;
  }
}

void end_at_joint_on_ray(std::vector<JointGeometry>& all, std::size_t j) {
  JointGeometry& g = all[j];
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < all.size(); ++k) {
    const glm::dvec3 to = all[k].centre - g.centre;
    const double along = glm::dot(to, g.x), dist = glm::length(to);
    if (dist >= kMinLengthMm && along >= kOnRayCos * dist && dist < nearest) {
      nearest = dist;
      g.end = all[k].centre;
      g.end_joint = static_cast<int>(k);
    }
  }
  if (!g.end) g.no_bone_reason = "an end site: no child, and no joint on its X ray";
}

int depth(const std::vector<JointGeometry>& all, int j) {
  int d = 0;
  for (int p = all[j].parent; p >= 0; p = all[p].parent) ++d;
  return d;
}

std::vector<SkinBone> bones_from(std::vector<JointGeometry> g, const SkinBoneOptions& options,
                                 std::vector<std::string>* notes) {
  const std::size_t n = g.size();
  std::vector<bool> has_bone(n, false);
  for (std::size_t j = 0; j < n; ++j) {
    if (std::find(options.exclude.begin(), options.exclude.end(), g[j].name) != options.exclude.end()) {
      g[j].no_bone_reason = "excluded by the caller";
      continue;
    }
    if (!g[j].end) continue;
    if (glm::length(*g[j].end - g[j].centre) < kMinLengthMm) {
      g[j].no_bone_reason = "its segment is shorter than 1e-6 mm";
      continue;
    }
    has_bone[j] = true;
  }
  // Coincident segments: one bone, for the joint the chain continues through, else the deepest.
  for (std::size_t a = 0; a < n; ++a) {
    if (!has_bone[a]) continue;
    std::vector<std::size_t> group{a};
    for (std::size_t b = a + 1; b < n; ++b)
      if (has_bone[b] && glm::length(g[b].centre - g[a].centre) < kSameMm &&
          glm::length(*g[b].end - *g[a].end) < kSameMm)
        group.push_back(b);
    if (group.size() == 1) continue;
    std::size_t keep = group[0];
    bool continues = false;
    for (std::size_t m : group) {
      const int e = g[m].end_joint;
      if (e >= 0 && g[e].parent == static_cast<int>(m)) keep = m, continues = true;
    }
    if (!continues)
      for (std::size_t m : group)
        if (depth(g, static_cast<int>(m)) > depth(g, static_cast<int>(keep))) keep = m;
    for (std::size_t m : group)
      if (m != keep) {
        has_bone[m] = false;
        g[m].no_bone_reason = fmt::format("its segment is {}'s", g[keep].name);
      }
  }
  // A rigid joint continuing its parent's bone in a straight line: merged into the parent's bone.
  std::vector<int> owner(n, -1);  // the joint whose bone holds this joint's segment
  std::vector<glm::dvec3> end(n);
  for (std::size_t j = 0; j < n; ++j)
    if (has_bone[j]) owner[j] = static_cast<int>(j), end[j] = *g[j].end;
  for (std::size_t j = 0; j < n; ++j) {
    const int p = g[j].parent;
    if (!has_bone[j] || !g[j].rigid || p < 0 || owner[p] < 0) continue;
    const int o = owner[p];
    const glm::dvec3 parent_dir = end[o] - g[o].centre, dir = end[j] - g[j].centre;
    if (glm::length(end[o] - g[j].centre) >= kSameMm ||
        glm::dot(parent_dir, dir) < kOnRayCos * glm::length(parent_dir) * glm::length(dir))
      continue;
    end[o] = end[j];
    has_bone[j] = false;
    owner[j] = o;
    g[j].no_bone_reason = fmt::format("rigid on {} and in line with its bone, which now spans both", g[o].name);
  }
  std::vector<SkinBone> bones;
  for (std::size_t j = 0; j < n; ++j) {
    if (has_bone[j])
      bones.push_back({g[j].name, g[j].centre, end[j]});
    else if (notes)
      notes->push_back(fmt::format("joint '{}' carries no skin weight of its own: {}", g[j].name,
                                   g[j].no_bone_reason.empty() ? "no bone" : g[j].no_bone_reason));
  }
  return bones;
}

}  // namespace

std::vector<SkinBone> skin_bones(const rig::Rig& rig, const SkinBoneOptions& options, std::vector<std::string>* notes) {
  std::vector<JointGeometry> g(rig.joints.size());
  for (std::size_t j = 0; j < rig.joints.size(); ++j) {
    const rig::RigJoint& r = rig.joints[j];
    g[j].name = r.name;
    g[j].parent = r.parent.empty() ? -1 : rig.index(r.parent);
    if (!r.parent.empty() && (g[j].parent < 0 || g[j].parent >= static_cast<int>(j)))
      throw InvalidInputError(
          fmt::format("skin bones: rig joint '{}' has parent '{}', which is not an earlier joint", r.name, r.parent));
    g[j].centre = r.centre;
    g[j].x = r.x_axis();
    if (!finite(g[j].centre) || !finite(g[j].x) || std::abs(glm::length(g[j].x) - 1.0) > 1e-6)
      throw InvalidInputError(
          fmt::format("skin bones: rig joint '{}' has a non-finite centre or a bad X axis", r.name));
    g[j].rigid =
        !r.parent.empty() && std::all_of(r.limits_deg.begin(), r.limits_deg.end(),
                                         [](const rig::AngleRange& a) { return a.min_deg == 0.0 && a.max_deg == 0.0; });
  }
  for (std::size_t j = 0; j < rig.joints.size(); ++j) {
    const int aim = rig.joints[j].aim.empty() ? -1 : rig.index(rig.joints[j].aim);
    if (aim >= 0) {
      g[j].end = g[aim].centre;
      g[j].end_joint = aim;
    } else {
      end_at_farthest_child(g, j);
    }
  }
  return bones_from(std::move(g), options, notes);
}

std::vector<SkinBone> skin_bones(const MotionCycle& cycle, const SkinBoneOptions& options,
                                 std::vector<std::string>* notes) {
  const std::size_t n = cycle.joints.size();
  std::vector<JointGeometry> g(n);
  for (std::size_t j = 0; j < n; ++j) {
    const MotionJoint& m = cycle.joints[j];
    g[j].name = m.name;
    g[j].parent = m.parent.empty() ? -1 : cycle.index(m.parent);
    if (!m.parent.empty() && (g[j].parent < 0 || g[j].parent >= static_cast<int>(j)))
      throw InvalidInputError(
          fmt::format("skin bones: cycle joint '{}' has parent '{}', which is not an earlier joint", m.name, m.parent));
    g[j].centre = glm::dvec3(m.rest_world[3]);
    const glm::dvec3 x(m.rest_world[0]);
    if (!finite(g[j].centre) || !finite(x) || glm::length(x) < 1e-12)
      throw InvalidInputError(
          fmt::format("skin bones: cycle joint '{}' has a non-finite or zero rest transform", m.name));
    g[j].x = glm::normalize(x);
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (g[j].parent >= 0 && cycle.frame_count() > 0) {
      bool constant = true;
      const glm::dmat4 first = cycle.local(0, j);
      for (std::size_t f = 1; f < cycle.frame_count() && constant; ++f) {
        const glm::dmat4 l = cycle.local(f, j);
        for (int c = 0; c < 4 && constant; ++c)
          for (int r = 0; r < 4 && constant; ++r)
            constant = std::abs(l[c][r] - first[c][r]) <= 1e-9 * (1.0 + std::abs(first[c][r]));
      }
      g[j].rigid = constant;
    }
    const bool has_child =
        std::any_of(g.begin(), g.end(), [&](const JointGeometry& k) { return k.parent == static_cast<int>(j); });
    if (has_child)
      end_at_farthest_child(g, j);
    else
      end_at_joint_on_ray(g, j);
  }
  return bones_from(std::move(g), options, notes);
}

namespace {

bool limb_joint(const std::string& joint) {
  const bool sided = joint.starts_with("l_") || joint.starts_with("r_");
  return sided && !joint.ends_with("coracoid") && !joint.ends_with("scapula");
}

}  // namespace

glm::dvec3 closest_on_segment(const glm::dvec3& p, const SkinBone& b) {
  const glm::dvec3 d = b.end - b.start;
  const double len2 = glm::dot(d, d);
  const double t = len2 > 0.0 ? std::clamp(glm::dot(p - b.start, d) / len2, 0.0, 1.0) : 0.0;
  return b.start + t * d;
}

std::vector<SkinBone> trunk_surface_points(const std::vector<std::pair<std::string, const TriMesh*>>& bone_meshes,
                                           const MotionCycle& cycle, const std::vector<SkinBone>& segments,
                                           std::size_t max_points) {
  std::vector<SkinBone> points;
  if (max_points == 0) return points;
  auto nearest_is_limb = [&](const glm::dvec3& p) {
    double best = std::numeric_limits<double>::infinity();
    bool limb = false;
    for (const SkinBone& s : segments)
      if (const double d = glm::length(closest_on_segment(p, s) - p); d < best) best = d, limb = limb_joint(s.joint);
    return limb;
  };
  for (const auto& [name, mesh] : bone_meshes) {
    if (mesh == nullptr || mesh->vertices.empty()) continue;
    const BoneAttachment a = attach_bone(name, cycle);
    if (a.joint != "root" && a.joint != "sacrum") continue;
    // Every k-th vertex: a decimated bone mesh spreads its vertices over the surface about evenly.
    const std::size_t n = mesh->vertices.size(), step = (n + max_points - 1) / max_points;
    for (std::size_t v = 0; v < n; v += step)
      if (!nearest_is_limb(mesh->vertices[v])) points.push_back({a.joint, mesh->vertices[v], mesh->vertices[v]});
  }
  return points;
}

}  // namespace ivorybill::motion
