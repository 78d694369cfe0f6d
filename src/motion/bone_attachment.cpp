#include "motion/bone_attachment.h"

#include <map>
#include <regex>

#include <fmt/format.h>

#include "core/error.h"
#include "motion/nearest_rotation.h"

namespace ivorybill::motion {
namespace {

// The rig's hierarchy (docs/rig.md) by joint name without the side prefix: a joint's parent, for the
// fallback when a cycle lacks a joint. The shoulder's parent is the coracoid (the root when there is none);
// neck_k's is neck_(k-1), neck_1's the root, the head's neck_5 (the rig's five neck joints).
std::string rig_parent(const std::string& joint) {
  static const std::map<std::string, std::string> sided = {{"coracoid", "root"},
                                                           {"scapula", "root"},
                                                           {"shoulder", "coracoid"},
                                                           {"arm_turn", "shoulder"},
                                                           {"elbow", "arm_turn"},
                                                           {"ulna", "elbow"},
                                                           {"radius", "elbow"},
                                                           {"wrist", "ulna"},
                                                           {"carpometacarpus", "wrist"},
                                                           {"major_digit", "carpometacarpus"},
                                                           {"alula", "carpometacarpus"},
                                                           {"hip", "sacrum"},
                                                           {"knee", "hip"},
                                                           {"ankle", "knee"},
                                                           {"foot", "ankle"}};
  static const std::map<std::string, std::string> midline = {
      {"sacrum", "root"}, {"pygostyle", "sacrum"}, {"furcula", "root"}, {"head", "neck_5"}};
  std::smatch m;
  if (std::regex_match(joint, m, std::regex(R"(([lr]_)(.+))"))) {
    const std::string side = m[1], rest = m[2];
    if (std::regex_match(rest, std::regex(R"(toe_[1-4])"))) return side + "foot";
    const auto it = sided.find(rest);
    if (it == sided.end()) return "";
    // Midline parents (root, sacrum) carry no side.
    return it->second == "root" || it->second == "sacrum" ? it->second : side + it->second;
  }
  if (std::regex_match(joint, m, std::regex(R"(neck_([0-9]+))"))) {
    const int k = std::stoi(m[1]);
    return k <= 1 ? "root" : fmt::format("neck_{}", k - 1);
  }
  const auto it = midline.find(joint);
  return it == midline.end() ? "" : it->second;
}

}  // namespace

std::string bone_rig_joint(const std::string& bone) {
  static const std::map<std::string, std::string> sided = {{"humerus", "arm_turn"},
                                                           {"ulna", "ulna"},
                                                           {"radius", "radius"},
                                                           {"radioulna", "ulna"},
                                                           {"carpometacarpus", "carpometacarpus"},
                                                           {"major_digit", "major_digit"},
                                                           {"alular_digit", "alula"},
                                                           {"coracoid", "coracoid"},
                                                           {"scapula", "scapula"},
                                                           {"femur", "hip"},
                                                           {"tibiotarsus", "knee"},
                                                           {"tarsometatarsus", "ankle"},
                                                           {"toe_1", "toe_1"},
                                                           {"toe_2", "toe_2"},
                                                           {"toe_3", "toe_3"},
                                                           {"toe_4", "toe_4"}};
  static const std::map<std::string, std::string> midline = {
      {"skull", "head"},   {"neck", "neck_1"},         {"synsacrum", "sacrum"}, {"pygostyle", "pygostyle"},
      {"sternum", "root"}, {"thoracic_spine", "root"}, {"furcula", "furcula"}};
  std::smatch m;
  if (std::regex_match(bone, m, std::regex(R"(([lr]_)(.+))"))) {
    const auto it = sided.find(m[2].str());
    return it == sided.end() ? "" : m[1].str() + it->second;
  }
  if (std::regex_match(bone, m, std::regex(R"(cervical_([1-9][0-9]?))"))) return "neck_" + m[1].str();
  const auto it = midline.find(bone);
  return it == midline.end() ? "" : it->second;
}

BoneAttachment attach_bone(const std::string& bone, const MotionCycle& cycle) {
  BoneAttachment a;
  const std::string own = bone_rig_joint(bone);
  if (own.empty()) {
    a.note = fmt::format("bone '{}' is not one the rig names, so no joint moves it", bone);
    return a;
  }
  for (std::string joint = own; !joint.empty(); joint = rig_parent(joint)) {
    const int index = cycle.index(joint);
    if (index < 0) continue;
    a.joint = joint;
    a.joint_index = index;
    a.fallback = joint != own;
    if (a.fallback) a.note = fmt::format("bone '{}' rides on '{}': the cycle has no joint '{}'", bone, joint, own);
    return a;
  }
  a.note = fmt::format("bone '{}': the cycle has neither its joint '{}' nor any ancestor of it", bone, own);
  return a;
}

TriMesh moved_bone(const TriMesh& rest_mesh, const MotionCycle& cycle, std::size_t frame, std::size_t joint) {
  if (frame >= cycle.frame_count())
    throw InvalidInputError(
        fmt::format("moved_bone: frame {} is outside the cycle's {} frames", frame, cycle.frame_count()));
  if (joint >= cycle.joints.size() || joint >= cycle.world[frame].size())
    throw InvalidInputError(
        fmt::format("moved_bone: joint {} is outside the cycle's {} joints", joint, cycle.joints.size()));
  const std::string& name = cycle.joints[joint].name;
  const glm::dmat4 now = rigid_part(cycle.world[frame][joint], fmt::format("joint '{}' at frame {}", name, frame));
  const glm::dmat4 rest = rigid_part(cycle.joints[joint].rest_world, fmt::format("joint '{}' rest pose", name));
  // inverse of a rigid transform: transpose the rotation, rotate the negated translation back.
  const glm::dmat3 rest_r_t = glm::transpose(glm::dmat3(rest));
  const glm::dmat3 r = glm::dmat3(now) * rest_r_t;
  const glm::dvec3 t = glm::dvec3(now[3]) - r * glm::dvec3(rest[3]);
  TriMesh moved = rest_mesh;
  for (glm::dvec3& p : moved.vertices) p = r * p + t;
  return moved;
}

}  // namespace ivorybill::motion
