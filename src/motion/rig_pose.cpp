#include "motion/rig_pose.h"

#include <algorithm>
#include <cmath>

#include "rig/rigid_transform.h"

namespace ivorybill::motion {
namespace {

// The rig's coracoid when the wing's shoulder hangs on it (the coracoid's joint is its sternal end), else -1.
int shoulder_coracoid(const rig::Rig& rig, const WingChain& chain) {
  const int shoulder = rig.index(chain.joint_name(WingJoint::shoulder));
  const std::string& parent = rig.joints[static_cast<std::size_t>(shoulder)].parent;
  return parent == chain.prefix() + "coracoid" ? rig.index(parent) : -1;
}

// The local turn of joint j that turns its bone by the world rotation q about the joint's centre (the rig at
// rest above it): world = T(centre) q R_rest = T(centre) R_rest (R_rest^T q R_rest).
glm::dmat3 world_turn_as_local(const rig::Rig& rig, int j, const glm::dmat3& q) {
  const glm::dmat3 r(rig.joints[static_cast<std::size_t>(j)].rest_world);
  return glm::transpose(r) * q * r;
}

}  // namespace

std::vector<glm::dmat4> pose_rig(const rig::Rig& rig, const RigPose& pose) {
  std::vector<glm::dmat4> world(rig.joints.size());
  for (std::size_t j = 0; j < rig.joints.size(); ++j) {
    const rig::RigJoint& rj = rig.joints[j];
    const int p = rj.parent.empty() ? -1 : rig.index(rj.parent);
    glm::dmat4 w = p < 0 ? rj.rest_local : world[static_cast<std::size_t>(p)] * rj.rest_local;
    if (const auto t = pose.turns.find(static_cast<int>(j)); t != pose.turns.end()) w = w * glm::dmat4(t->second);
    if (const auto o = pose.offsets.find(static_cast<int>(j)); o != pose.offsets.end())
      w[3] += glm::dvec4(o->second, 0.0);
    world[j] = w;
  }
  return world;
}

glm::dvec3 girdle_shoulder_offset(const rig::Rig& rig, const WingChain& chain, double outward_mm,
                                  const glm::dvec3& outward, GirdleOptions::Coracoid motion) {
  const int coracoid = shoulder_coracoid(rig, chain);
  if (motion == GirdleOptions::Coracoid::slide || coracoid < 0 || outward_mm == 0.0) return outward_mm * outward;
  const glm::dvec3 foot = rig.joints[static_cast<std::size_t>(coracoid)].centre;
  const glm::dvec3 v = rig.joint(chain.joint_name(WingJoint::shoulder)).centre - foot;
  const double length = glm::length(v), lateral = glm::dot(v, outward);
  const glm::dvec3 across = v - lateral * outward;  // the strut's part in the plane normal to outward
  if (glm::length(across) < 1e-6 * length) return outward_mm * outward;  // a strut along outward cannot swing out
  // The swing keeps the strut's length; its lateral part grows by outward_mm, at most to sin 80 deg of it.
  constexpr double kMaxSwing = 0.984807753012208;  // sin 80 deg
  const double moved = std::clamp(lateral + outward_mm, -kMaxSwing * length, kMaxSwing * length);
  const glm::dvec3 swung = moved * outward + std::sqrt(length * length - moved * moved) * glm::normalize(across);
  return swung - v;
}

void add_wing_pose(const rig::Rig& rig, const WingChain& chain, const WingAngles& a, const glm::dvec3& shoulder_offset,
                   GirdleOptions::Coracoid motion, RigPose& pose) {
  auto at = [&](WingJoint j) { return rig.index(chain.joint_name(j)); };
  auto dof = [&](WingDof d) { return a[static_cast<std::size_t>(d)]; };
  const int shoulder = at(WingJoint::shoulder);
  glm::dmat3 shoulder_turn = chain.shoulder_rotation(dof(WingDof::shoulder_z), dof(WingDof::shoulder_y));
  pose.turns[at(WingJoint::arm_turn)] = joint_rotation(dof(WingDof::arm_turn_x), 0.0, 0.0);
  pose.turns[at(WingJoint::elbow)] = joint_rotation(0.0, dof(WingDof::elbow_y), dof(WingDof::elbow_z));
  pose.turns[at(WingJoint::wrist)] = joint_rotation(0.0, dof(WingDof::wrist_y), dof(WingDof::wrist_z));

  // The girdle's spread (thesis 5.2.1). slide: the coracoid carries the shoulder outward and the scapula goes
  // along, both rigid. swing: the coracoid and the scapula turn about their fixed ends (the sternum's and the
  // thorax's) to meet the moved shoulder; the wing, the coracoid's child, is turned back so that it keeps the
  // orientation its angles give it, and moved by what the coracoid's swing left of the offset (nothing for an
  // offset from girdle_shoulder_offset).
  const int coracoid = shoulder_coracoid(rig, chain), scapula = rig.index(chain.prefix() + "scapula");
  const bool moves = shoulder_offset != glm::dvec3(0.0);
  if (motion == GirdleOptions::Coracoid::slide || !moves) {
    pose.turns[shoulder] = shoulder_turn;
    pose.offsets[coracoid >= 0 ? coracoid : shoulder] = shoulder_offset;
    if (scapula >= 0) pose.offsets[scapula] = shoulder_offset;
    return;
  }
  const glm::dvec3 head = rig.joints[static_cast<std::size_t>(shoulder)].centre, moved = head + shoulder_offset;
  auto aim = [&](int j) {
    const glm::dvec3 end = rig.joints[static_cast<std::size_t>(j)].centre;
    return rig::rotation_between(glm::normalize(head - end), glm::normalize(moved - end));
  };
  glm::dvec3 shoulder_shift = shoulder_offset;
  if (coracoid >= 0) {
    const glm::dmat3 q = aim(coracoid);
    pose.turns[coracoid] = world_turn_as_local(rig, coracoid, q);
    shoulder_turn = world_turn_as_local(rig, shoulder, glm::transpose(q)) * shoulder_turn;
    const glm::dvec3 foot = rig.joints[static_cast<std::size_t>(coracoid)].centre;
    shoulder_shift = moved - (foot + q * (head - foot));
  }
  pose.turns[shoulder] = shoulder_turn;
  pose.offsets[shoulder] = shoulder_shift;
  if (scapula >= 0) pose.turns[scapula] = world_turn_as_local(rig, scapula, aim(scapula));
}

}  // namespace ivorybill::motion
