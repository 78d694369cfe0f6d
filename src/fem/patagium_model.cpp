#include "fem/patagium_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <glm/gtc/quaternion.hpp>

#include "core/error.h"
#include "fem/tet_boundary.h"

namespace ivorybill::fem {

namespace {

struct Bone {
  std::string set;  // the node set's name
  glm::dvec3 rest_start, rest_end, moved_start, moved_end;
  glm::dmat3 rest_frame, moved_frame;  // columns x (along the bone), y, z (normal to the wing's plane)
};

glm::dmat3 bone_frame(const glm::dvec3& start, const glm::dvec3& end, const glm::dvec3& plane_normal,
                      const std::string& what) {
  const glm::dvec3 along = end - start;
  if (!(glm::length(along) > 1e-6) || !(glm::length(plane_normal) > 1e-9))
    throw InvalidInputError(
        fmt::format("patagium model: the {}'s joint centres coincide or are collinear with its "
                    "neighbour's; no frame for its motion",
                    what));
  const glm::dvec3 x = glm::normalize(along);
  glm::dvec3 z = plane_normal - glm::dot(plane_normal, x) * x;
  if (!(glm::length(z) > 1e-9))
    throw InvalidInputError(fmt::format("patagium model: the {} lies along its plane's normal", what));
  z = glm::normalize(z);
  return glm::dmat3(x, glm::cross(z, x), z);
}

double segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = b - a;
  const double t = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0, 1.0);
  return glm::length(p - (a + t * d));
}

}  // namespace

std::string PatagiumModelOptions::validate() const {
  if (!(attachment_band_mm > 0.0)) return fmt::format("attachment_band_mm is {}; it must be > 0", attachment_band_mm);
  if (!(max_attachment_gap_mm > 0.0))
    return fmt::format("max_attachment_gap_mm is {}; it must be > 0", max_attachment_gap_mm);
  if (!(leading_edge_band_mm >= 0.0))
    return fmt::format("leading_edge_band_mm is {}; it must be >= 0", leading_edge_band_mm);
  if (!(ligament_insertion_mm >= 0.0))
    return fmt::format("ligament_insertion_mm is {}; it must be >= 0", ligament_insertion_mm);
  if (!(ligament_width_mm >= 0.0)) return fmt::format("ligament_width_mm is {}; it must be >= 0", ligament_width_mm);
  if (!(collagen_end_fraction >= 0.0 && collagen_end_fraction < 0.5))
    return fmt::format("collagen_end_fraction is {}; it must be in [0, 0.5)", collagen_end_fraction);
  if (!(max_step_deg > 0.0 && max_step_deg <= 90.0))
    return fmt::format("max_step_deg is {}; it must be in (0, 90]", max_step_deg);
  for (const NeoHookean* m : {&materials.skin, &materials.ligament_elastic, &materials.ligament_collagen})
    if (!(m->c10_mpa > 0.0) || !(m->d1_per_mpa > 0.0))
      return fmt::format("material {} has C10 {} MPa and D1 {} /MPa; both must be > 0", m->name, m->c10_mpa,
                         m->d1_per_mpa);
  return "";
}

nlohmann::json PatagiumModel::to_json() const {
  nlohmann::json sets = nlohmann::json::object(), elements = nlohmann::json::object();
  for (const NodeSet& s : model.node_sets) sets[s.name] = s.nodes.size();
  for (const ElementSet& s : model.element_sets) elements[s.name] = s.elements.size();
  return {{"nodes", model.nodes.size()}, {"tetrahedra", model.tets.size()},  {"node_sets", sets},
          {"element_sets", elements},    {"load_steps", model.steps.size()}, {"max_rotation_deg", max_rotation_deg},
          {"attached", attached}};
}

PatagiumModel patagium_model(const FemModel& mesh, const WingJointCentres& rest, const WingJointCentres& moved,
                             const PatagiumModelOptions& o) {
  if (const std::string bad = o.validate(); !bad.empty()) throw ConfigError("patagium model: " + bad);
  PatagiumModel out;
  FemModel& m = out.model;
  m.nodes = mesh.nodes;
  m.tets = mesh.tets;

  const auto wing_normal = [](const WingJointCentres& j) {
    return glm::cross(j.elbow - j.shoulder, j.wrist - j.elbow);
  };
  const auto hand_normal = [](const WingJointCentres& j) { return glm::cross(j.wrist - j.elbow, j.digit - j.wrist); };
  std::vector<Bone> bones = {
      {"HUMERUS", rest.shoulder, rest.elbow, moved.shoulder, moved.elbow, {}, {}},
      {"FOREARM", rest.elbow, rest.wrist, moved.elbow, moved.wrist, {}, {}},
      {"HAND", rest.wrist, rest.digit, moved.wrist, moved.digit, {}, {}},
  };
  for (std::size_t b = 0; b < bones.size(); ++b) {
    Bone& bone = bones[b];
    const std::string what = b == 0 ? "humerus" : b == 1 ? "forearm" : "hand";
    bone.rest_frame = bone_frame(bone.rest_start, bone.rest_end, b < 2 ? wing_normal(rest) : hand_normal(rest), what);
    bone.moved_frame =
        bone_frame(bone.moved_start, bone.moved_end, b < 2 ? wing_normal(moved) : hand_normal(moved), what);
  }

  // Attachments: each bone's nodes within the band of the membrane's closest approach to its axis, a node
  // going to the nearest of the bones that claim it.
  const std::size_t n = m.nodes.size();
  std::vector<std::array<double, 3>> distance(n);
  std::array<double, 3> closest{1e300, 1e300, 1e300};
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t b = 0; b < 3; ++b) {
      distance[v][b] = segment_distance(m.nodes[v], bones[b].rest_start, bones[b].rest_end);
      // The hand holds only membrane past the wrist: at the wrist's corner its turn (the largest of the wing's
      // between tucked and spread) would drag the corner through the forearm's part of the membrane.
      const glm::dvec3 along = bones[b].rest_end - bones[b].rest_start;
      if (b == 2 && glm::dot(m.nodes[v] - bones[b].rest_start, along) <= 0.0) distance[v][b] = 1e300;
      closest[b] = std::min(closest[b], distance[v][b]);
    }
  std::vector<int> owner(n, -1);
  for (std::size_t v = 0; v < n; ++v) {
    double best = 1e300;
    for (std::size_t b = 0; b < 3; ++b)
      if (closest[b] <= o.max_attachment_gap_mm && distance[v][b] <= closest[b] + o.attachment_band_mm &&
          distance[v][b] < best) {
        best = distance[v][b];
        owner[v] = static_cast<int>(b);
      }
  }
  // Where two bones' attachments meet (the elbow's and the wrist's corners) a tetrahedron with nodes on both
  // would be moved by two rigid motions at once and crushed as the joint turns: such nodes are freed, twice,
  // so that free membrane lies between any two bones.
  for (int round = 0; round < 2; ++round) {
    std::vector<std::uint8_t> contested(n, 0);
    for (const Tet4& t : m.tets) {
      int first = -1;
      bool mixed = false;
      for (std::int32_t v : t) {
        const int b = owner[static_cast<std::size_t>(v)];
        if (b < 0) continue;
        if (first < 0) first = b;
        mixed = mixed || b != first;
      }
      if (mixed)
        for (std::int32_t v : t) contested[static_cast<std::size_t>(v)] = 1;
    }
    for (std::size_t v = 0; v < n; ++v)
      if (contested[v]) owner[v] = -1;
  }
  // The leading edge: along the shoulder-wrist line, in bins of 2 mm, the free boundary nodes that reach
  // farthest forward (away from the elbow) within the band.
  const glm::dvec3 s0 = rest.shoulder, s1 = rest.wrist;
  const glm::dvec3 along = glm::normalize(s1 - s0);
  glm::dvec3 forward = (s0 - rest.elbow) - glm::dot(s0 - rest.elbow, along) * along;
  forward = glm::normalize(forward -
                           glm::dot(forward, glm::normalize(wing_normal(rest))) * glm::normalize(wing_normal(rest)));
  // Only nodes over the shoulder-wrist segment: past its ends the foremost rim is the arm's edge (the joint
  // triangle of a folded wing is obtuse at the shoulder or the wrist).
  // And only nodes in the triangle's front half: where the fold is narrow over a stretch of the chord (a wing
  // folded tight at the shoulder), a bin's foremost node can be the rim by the elbow, which is no leading edge.
  const double chord = glm::length(s1 - s0);
  const double elbow_depth = -glm::dot(rest.elbow - s0, forward);
  const auto over_chord = [&](std::int32_t v) {
    const glm::dvec3 d = m.nodes[static_cast<std::size_t>(v)] - s0;
    const double t = glm::dot(d, along);
    return t >= 0.0 && t <= chord && glm::dot(d, forward) >= -0.5 * elbow_depth;
  };
  std::map<int, double> reach;
  const std::vector<std::int32_t> rim = boundary_nodes(m);
  for (std::int32_t v : rim) {
    if (owner[static_cast<std::size_t>(v)] >= 0 || !over_chord(v)) continue;
    const glm::dvec3 d = m.nodes[static_cast<std::size_t>(v)] - s0;
    const int bin = static_cast<int>(std::floor(glm::dot(d, along) / 2.0));
    const double f = glm::dot(d, forward);
    const auto [it, fresh] = reach.try_emplace(bin, f);
    if (!fresh) it->second = std::max(it->second, f);
  }
  NodeSet leading{"LEADING_EDGE", {}};
  double t_min = 1e300, t_max = -1e300;
  for (std::int32_t v : rim) {
    if (owner[static_cast<std::size_t>(v)] >= 0 || !over_chord(v)) continue;
    const glm::dvec3 d = m.nodes[static_cast<std::size_t>(v)] - s0;
    const double t = glm::dot(d, along);
    if (glm::dot(d, forward) < reach[static_cast<int>(std::floor(t / 2.0))] - o.leading_edge_band_mm) continue;
    leading.nodes.push_back(v);
    if (t < t_min) t_min = t, out.chord_start = v;
    if (t > t_max) t_max = t, out.chord_end = v;
  }
  if (leading.nodes.empty())
    throw InvalidInputError("patagium model: the membrane has no free boundary in front of the arm: no leading edge");
  // The ligament's ends insert on the bones: the leading edge's first millimetres move with the humerus, its
  // last with the forearm, so that the ligament spans shoulder to wrist as the wing opens.
  for (std::int32_t v : leading.nodes) {
    const double t = glm::dot(m.nodes[static_cast<std::size_t>(v)] - s0, along);
    if (t <= t_min + o.ligament_insertion_mm && closest[0] <= o.max_attachment_gap_mm)
      owner[static_cast<std::size_t>(v)] = 0;
    else if (t >= t_max - o.ligament_insertion_mm && closest[1] <= o.max_attachment_gap_mm)
      owner[static_cast<std::size_t>(v)] = 1;
  }
  std::vector<std::size_t> attached_bones;
  for (std::size_t b = 0; b < 3; ++b) {
    NodeSet s{bones[b].set, {}};
    for (std::size_t v = 0; v < n; ++v)
      if (owner[v] == static_cast<int>(b)) s.nodes.push_back(static_cast<std::int32_t>(v));
    if (s.nodes.empty()) continue;
    attached_bones.push_back(b);
    out.attached.push_back(s.name);
    m.node_sets.push_back(std::move(s));
  }
  if (attached_bones.size() < 2)
    throw InvalidInputError(fmt::format(
        "patagium model: the membrane comes within max_attachment_gap_mm {} mm of {} bone axis (closest: humerus "
        "{:.1f}, forearm {:.1f}, hand {:.1f} mm); a membrane held by fewer than two bones only moves rigidly",
        o.max_attachment_gap_mm, attached_bones.size(), closest[0], closest[1], closest[2]));

  m.node_sets.push_back(leading);

  // Element sets: the ligament's band behind the leading edge, its ends collagen, its middle elastic.
  ElementSet skin{"SKIN", {}, o.materials.skin.name}, collagen{"LIG_COLLAGEN", {}, o.materials.ligament_collagen.name},
      elastic{"LIG_ELASTIC", {}, o.materials.ligament_elastic.name};
  const double span = t_max - t_min;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    glm::dvec3 c(0.0);
    for (std::int32_t v : m.tets[t]) c += 0.25 * m.nodes[static_cast<std::size_t>(v)];
    double near = 1e300;
    for (std::int32_t v : leading.nodes) near = std::min(near, glm::length(c - m.nodes[static_cast<std::size_t>(v)]));
    const auto index = static_cast<std::int32_t>(t);
    if (near > o.ligament_width_mm) {
      skin.elements.push_back(index);
      continue;
    }
    const double u = span > 0 ? (glm::dot(c - s0, along) - t_min) / span : 0.5;
    (u < o.collagen_end_fraction || u > 1.0 - o.collagen_end_fraction ? collagen : elastic).elements.push_back(index);
  }
  m.materials = {o.materials.skin, o.materials.ligament_elastic, o.materials.ligament_collagen};
  for (ElementSet* s : {&skin, &elastic, &collagen})
    if (!s->elements.empty()) m.element_sets.push_back(std::move(*s));

  // The load: each attached bone's rigid motion, in steps along the chain's arcs. The motions are interpolated down
  // the chain, so that the wing stays jointed between the poses: the humerus's rotation and its shoulder's
  // position, then each further bone's rotation relative to the one before (about the wing plane's normal, the
  // joint's own opening), its proximal joint carried by the bone before. Interpolating each bone on its own would
  // pull the bones apart at their joints halfway (a humerus turning 140 degrees puts its elbow tens of millimetres
  // off the chord the forearm's elbow would follow) and tear the membrane between them.
  std::array<glm::dquat, 3> rotation, relative;
  for (std::size_t b = 0; b < 3; ++b) {
    rotation[b] = glm::quat_cast(bones[b].moved_frame * glm::transpose(bones[b].rest_frame));
    relative[b] = b == 0 ? rotation[b] : glm::inverse(rotation[b - 1]) * rotation[b];
  }
  for (std::size_t b : attached_bones)
    out.max_rotation_deg =
        std::max({out.max_rotation_deg, glm::degrees(glm::angle(rotation[b])), glm::degrees(glm::angle(relative[b]))});
  // Where a bone's proximal joint ends up, carried by the bone before, against where the second pose has it (the
  // bone lengths of two poses differ a little): the difference is ramped in.
  std::array<glm::dvec3, 3> joint_gap{};
  for (std::size_t b = 1; b < 3; ++b)
    joint_gap[b] =
        bones[b].moved_start -
        (bones[b - 1].moved_start + glm::mat3_cast(rotation[b - 1]) * (bones[b].rest_start - bones[b - 1].rest_start));
  const int steps = std::max(1, static_cast<int>(std::ceil(out.max_rotation_deg / o.max_step_deg - 1e-9)));
  const glm::dquat identity(1.0, 0.0, 0.0, 0.0);
  for (int k = 1; k <= steps; ++k) {
    const double f = static_cast<double>(k) / steps;
    std::array<glm::dmat3, 3> r;
    std::array<glm::dvec3, 3> origin;
    glm::dquat q = identity;
    for (std::size_t b = 0; b < 3; ++b) {
      q = q * glm::slerp(identity, relative[b], f);
      r[b] = glm::mat3_cast(q);
      origin[b] = b == 0
                      ? bones[0].rest_start + f * (bones[0].moved_start - bones[0].rest_start)
                      : origin[b - 1] + r[b - 1] * (bones[b].rest_start - bones[b - 1].rest_start) + f * joint_gap[b];
    }
    LoadStep step{fmt::format("pose_{}", k), {}};
    for (std::size_t b : attached_bones) {
      const NodeSet& set = *std::find_if(m.node_sets.begin(), m.node_sets.end(),
                                         [&](const NodeSet& s) { return s.name == bones[b].set; });
      std::vector<glm::dvec3> u;
      for (std::int32_t v : set.nodes) {
        const glm::dvec3& x = m.nodes[static_cast<std::size_t>(v)];
        u.push_back(r[b] * (x - bones[b].rest_start) + origin[b] - x);
      }
      step.displacement_mm[set.name] = std::move(u);
    }
    m.steps.push_back(std::move(step));
  }
  validate(m);
  return out;
}

}  // namespace ivorybill::fem
