#include "motion/skin_measures.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "motion/bone_attachment.h"

namespace ivorybill::motion {

double enclosed_volume_mm3(const std::vector<glm::dvec3>& p, const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += glm::dot(p[static_cast<std::size_t>(t[0])],
                  glm::cross(p[static_cast<std::size_t>(t[1])], p[static_cast<std::size_t>(t[2])]));
  return v / 6.0;
}

double cross_section_area_mm2(const std::vector<glm::dvec3>& p, const TriMesh& m, const glm::dvec3& centre,
                              const glm::dvec3& normal, double radius_mm) {
  const glm::dvec3 n = glm::normalize(normal);
  double area = 0.0;
  for (const auto& t : m.triangles) {
    glm::dvec3 q[3];
    double d[3];
    for (int k = 0; k < 3; ++k) {
      q[k] = p[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      d[k] = glm::dot(q[k] - centre, n);
    }
    // The segment where the plane cuts the triangle, oriented so that the triangle's outward normal, the
    // segment and the plane normal make a consistent loop: from the edge where d goes + to -, to the edge
    // where it goes - to +.
    glm::dvec3 enter(0.0), leave(0.0);
    int found = 0;
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      if ((d[k] >= 0.0) == (d[j] >= 0.0)) continue;
      const glm::dvec3 x = q[k] + (d[k] / (d[k] - d[j])) * (q[j] - q[k]);
      if (d[k] >= 0.0) {
        enter = x;
      } else {
        leave = x;
      }
      ++found;
    }
    if (found != 2) continue;
    if (glm::length(0.5 * (enter + leave) - centre) > radius_mm) continue;
    area += 0.5 * glm::dot(glm::cross(leave - centre, enter - centre), n);
  }
  return std::abs(area);
}

std::size_t inverted_triangles(const TriMesh& rest, const std::vector<glm::dvec3>& p,
                               const std::vector<glm::dmat3>& rotations) {
  std::size_t count = 0;
  for (const auto& t : rest.triangles) {
    const auto a = static_cast<std::size_t>(t[0]), b = static_cast<std::size_t>(t[1]),
               c = static_cast<std::size_t>(t[2]);
    const glm::dvec3 n0 = glm::cross(rest.vertices[b] - rest.vertices[a], rest.vertices[c] - rest.vertices[a]);
    const glm::dvec3 n1 = glm::cross(p[b] - p[a], p[c] - p[a]);
    if (glm::dot(n1, rotations[a] * n0) < 0.0) ++count;
  }
  return count;
}

double fraction_outside(const std::vector<glm::dvec3>& points, const std::vector<glm::dvec3>& p, const TriMesh& m) {
  if (points.empty()) return 0.0;
  std::size_t outside = 0;
  for (const glm::dvec3& x : points) {
    // Van Oosterom & Strackee's solid angle of each triangle seen from x; the sum over 4 pi is the winding number.
    double omega = 0.0;
    for (const auto& t : m.triangles) {
      const glm::dvec3 a = p[static_cast<std::size_t>(t[0])] - x, b = p[static_cast<std::size_t>(t[1])] - x,
                       c = p[static_cast<std::size_t>(t[2])] - x;
      const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
      const double num = glm::dot(a, glm::cross(b, c));
      const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(b, c) * la + glm::dot(c, a) * lb;
      omega += 2.0 * std::atan2(num, den);
    }
    if (omega / (4.0 * 3.14159265358979323846) < 0.5) ++outside;
  }
  return static_cast<double>(outside) / static_cast<double>(points.size());
}

namespace {

// The rigid part of joint j's motion from rest to the frame (columns orthonormalised: a stretched chain joint).
glm::dmat3 joint_turn(const MotionCycle& cycle, std::size_t frame, std::size_t j) {
  const glm::dmat3 r(cycle.world[frame][j] * glm::inverse(cycle.joints[j].rest_world));
  const glm::dvec3 x = glm::normalize(r[0]);
  const glm::dvec3 y = glm::normalize(r[1] - glm::dot(r[1], x) * x);
  return {x, y, glm::cross(x, y)};
}

// Per vertex, the rotation its weights blend its joints' turns into: the quaternions' weighted sum (signs in the
// hemisphere of the largest-weight joint), normalised, the rotation dual-quaternion skinning gives the vertex. A
// vertex weighted 0.5 to a joint turned 120 deg turns its skin by about 60 deg; measured against its dominant
// joint's full turn, a triangle that follows that blend looks half turned over.
std::vector<glm::dmat3> blended_turns(const SkinBinding& binding, const std::vector<glm::dmat3>& turns) {
  std::vector<glm::dquat> q;
  for (const glm::dmat3& t : turns) q.push_back(glm::quat_cast(t));
  std::vector<glm::dmat3> out;
  out.reserve(binding.vertex_count());
  for (std::size_t v = 0; v < binding.vertex_count(); ++v) {
    const glm::dquat q0 = q[binding.joint_index[v][0]];
    glm::dquat sum(0.0, 0.0, 0.0, 0.0);
    for (std::size_t i = 0; i < kMaxInfluences; ++i) {
      const glm::dquat qi = q[binding.joint_index[v][i]];
      sum += static_cast<double>(binding.weight[v][i]) * (glm::dot(qi, q0) < 0.0 ? -qi : qi);
    }
    out.push_back(glm::mat3_cast(glm::normalize(sum)));
  }
  return out;
}

struct Section {
  std::string name;
  glm::dvec3 centre, normal;
  double radius;
};

// The elbow's bisecting plane and the mid-forearm's, at a frame, per side the cycle has.
std::vector<Section> sections(const MotionCycle& cycle, std::size_t frame) {
  std::vector<Section> out;
  for (const char* side : {"l_", "r_"}) {
    const int s = cycle.index(std::string(side) + "shoulder"), e = cycle.index(std::string(side) + "elbow"),
              w = cycle.index(std::string(side) + "wrist");
    if (s < 0 || e < 0 || w < 0) continue;
    const glm::dvec3 ps = cycle.position(frame, static_cast<std::size_t>(s));
    const glm::dvec3 pe = cycle.position(frame, static_cast<std::size_t>(e));
    const glm::dvec3 pw = cycle.position(frame, static_cast<std::size_t>(w));
    const glm::dvec3 up = glm::normalize(pe - ps), fore = glm::normalize(pw - pe);
    const double forearm = glm::length(pw - pe);
    glm::dvec3 bisector = up + fore;
    if (glm::length(bisector) < 1e-6) bisector = fore;
    out.push_back({std::string(side) + "elbow", pe, glm::normalize(bisector), 0.35 * forearm});
    out.push_back({std::string(side) + "mid_forearm", 0.5 * (pe + pw), fore, 0.35 * forearm});
  }
  return out;
}

}  // namespace

SkinCycleMeasures measure_skin_cycle(const TriMesh& skin, const SkinBinding& binding, const MotionCycle& cycle,
                                     const std::vector<std::vector<glm::dvec3>>& frames,
                                     const std::vector<std::pair<int, const TriMesh*>>& bones, std::size_t phases,
                                     std::size_t bone_points) {
  SkinCycleMeasures m;
  m.rest_volume_mm3 = enclosed_volume_mm3(skin.vertices, skin);
  // At rest the joints are at rest_world: the sections of the rest pose are those of a rest cycle's frame.
  MotionCycle rest = cycle;
  for (auto& frame : rest.world)
    for (std::size_t j = 0; j < rest.joints.size(); ++j) frame[j] = rest.joints[j].rest_world;
  for (const Section& s : sections(rest, 0))
    m.rest_section_mm2[s.name] = cross_section_area_mm2(skin.vertices, skin, s.centre, s.normal, s.radius);
  std::vector<int> joint_of;
  for (const std::string& j : binding.joints) joint_of.push_back(cycle.index(j));
  for (std::size_t f = 0; f < frames.size(); ++f) {
    m.volume_mm3.push_back(enclosed_volume_mm3(frames[f], skin));
    for (const Section& s : sections(cycle, f))
      m.section_mm2[s.name].push_back(cross_section_area_mm2(frames[f], skin, s.centre, s.normal, s.radius));
    std::vector<glm::dmat3> turns(binding.joints.size());
    for (std::size_t k = 0; k < binding.joints.size(); ++k)
      turns[k] = joint_of[k] >= 0 ? joint_turn(cycle, f, static_cast<std::size_t>(joint_of[k])) : glm::dmat3(1.0);
    std::vector<glm::dmat3> per_vertex;
    per_vertex.reserve(binding.vertex_count());
    for (std::size_t v = 0; v < binding.vertex_count(); ++v) per_vertex.push_back(turns[binding.joint_index[v][0]]);
    m.inverted.push_back(inverted_triangles(skin, frames[f], per_vertex));
    m.inverted_blended.push_back(inverted_triangles(skin, frames[f], blended_turns(binding, turns)));
  }
  // A sample of the bones' vertices, spread over all bones.
  std::size_t total = 0;
  for (const auto& [j, mesh] : bones) total += mesh ? mesh->vertices.size() : 0;
  const std::size_t stride = std::max<std::size_t>(1, total / std::max<std::size_t>(1, bone_points));
  std::vector<std::pair<int, glm::dvec3>> sample;
  std::size_t counter = 0;
  for (const auto& [j, mesh] : bones)
    if (mesh)
      for (const glm::dvec3& p : mesh->vertices)
        if (counter++ % stride == 0) sample.emplace_back(j, p);
  m.bone_points = sample.size();
  if (sample.empty() || frames.empty()) return m;
  std::vector<glm::dvec3> at_rest;
  for (const auto& [j, p] : sample) at_rest.push_back(p);
  m.bone_outside_rest = fraction_outside(at_rest, skin.vertices, skin);
  for (std::size_t k = 0; k < phases; ++k) {
    const std::size_t f = std::min(frames.size() - 1, k * frames.size() / phases);
    std::vector<glm::dvec3> moved;
    for (const auto& [j, p] : sample) {
      const auto jj = static_cast<std::size_t>(j);
      moved.push_back(glm::dvec3(cycle.world[f][jj] * glm::inverse(cycle.joints[jj].rest_world) * glm::dvec4(p, 1.0)));
    }
    m.bone_outside.emplace_back(f, fraction_outside(moved, frames[f], skin));
  }
  return m;
}

nlohmann::json SkinCycleMeasures::to_json() const {
  auto percent_range = [](const std::vector<double>& v, double rest) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return nlohmann::json{{"min_percent_of_rest", 100.0 * *lo / rest}, {"max_percent_of_rest", 100.0 * *hi / rest}};
  };
  nlohmann::json j;
  j["rest_volume_mm3"] = rest_volume_mm3;
  if (!volume_mm3.empty()) j["volume"] = percent_range(volume_mm3, rest_volume_mm3);
  nlohmann::json sec = nlohmann::json::object();
  for (const auto& [name, v] : section_mm2) {
    const auto r = rest_section_mm2.find(name);
    if (r == rest_section_mm2.end() || !(r->second > 0.0) || v.empty()) continue;
    sec[name] = percent_range(v, r->second);
    sec[name]["rest_mm2"] = r->second;
  }
  j["cross_sections"] = sec;
  j["inverted_triangles_max"] = inverted.empty() ? 0 : *std::max_element(inverted.begin(), inverted.end());
  j["inverted_triangles_blended_max"] =
      inverted_blended.empty() ? 0 : *std::max_element(inverted_blended.begin(), inverted_blended.end());
  j["bone_points"] = bone_points;
  j["bone_outside_fraction_rest"] = bone_outside_rest;
  double worst = bone_outside_rest;
  for (const auto& [f, x] : bone_outside) worst = std::max(worst, x);
  j["bone_outside_fraction_max"] = worst;
  return j;
}

}  // namespace ivorybill::motion
