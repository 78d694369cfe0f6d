// The whole rig posed: every joint's world transform from turns of some joints (about their own local axes,
// as wing_chain.h composes them) and translations of some (the girdle's spread of the shoulders), the rest of
// the skeleton following its parents rigidly.
#pragma once

#include <map>
#include <vector>

#include <glm/glm.hpp>

#include "motion/motion_cycle.h"
#include "motion/pectoral_girdle.h"
#include "motion/wing_chain.h"
#include "rig/rig_model.h"

namespace ivorybill::motion {

struct RigPose {
  std::map<int, glm::dmat3> turns;    // rig joint index -> local rotation applied after its rest transform
  std::map<int, glm::dvec3> offsets;  // rig joint index -> world translation of the joint (and its subtree)
};

using RigPoseFrames = std::vector<RigPose>;

// world[j] = T(offset_j) * world[parent] * rest_local[j] * turn_j, in the rig's joint order.
std::vector<glm::dmat4> pose_rig(const rig::Rig& rig, const RigPose& pose);

// Where the girdle's spread moves the shoulder when it pushes it `outward_mm` along the unit `outward`. With
// Coracoid::swing and a shoulder the rig hangs on its coracoid, the coracoid is a strut on the sternum: the
// shoulder swings on the sphere about the coracoid's sternal end (its joint), outward by outward_mm and a little
// toward the sternum; the swing stops at 80 deg off the plane normal to outward. Otherwise outward_mm * outward.
glm::dvec3 girdle_shoulder_offset(const rig::Rig& rig, const WingChain& chain, double outward_mm,
                                  const glm::dvec3& outward, GirdleOptions::Coracoid coracoid);

// The pose of one wing at the given angles added to `pose`, the shoulder moved by the girdle's shoulder_offset
// (girdle_shoulder_offset with the same `coracoid`). swing: the coracoid turns about its sternal end and the
// scapula about its posterior end so that both still meet the moved shoulder. slide: both move rigidly with the
// shoulder. Either way the wing keeps its orientation in the body, so its angles mean what they mean without
// the girdle.
void add_wing_pose(const rig::Rig& rig, const WingChain& chain, const WingAngles& angles,
                   const glm::dvec3& shoulder_offset, GirdleOptions::Coracoid coracoid, RigPose& pose);

}  // namespace ivorybill::motion
