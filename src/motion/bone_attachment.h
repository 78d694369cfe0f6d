// Which joint of a cycle moves each bone mesh of the rig stage (bones/<name>.vtp, names from
// rig/bone_naming.h and rig/bone_separation.h), and the mesh moved with it. Documented in
// docs/motion_exports.md.
//
// A bone rides on the rig joint at its proximal end, the one that turns it: l_humerus on l_arm_turn (which
// carries the humeral long-axis rotation), l_ulna on l_ulna, l_radius on l_radius, l_radioulna (a forearm in one
// piece) on l_ulna, l_carpometacarpus on l_carpometacarpus, l_major_digit on l_major_digit, l_alular_digit on
// l_alula, l_coracoid and l_scapula on theirs, furcula on furcula, l_femur on l_hip, l_tibiotarsus on l_knee,
// l_tarsometatarsus on l_ankle, l_toe_k on l_toe_k, skull on head, cervical_k on neck_k, neck (a column whose vertebrae
// were not separated) on neck_1, synsacrum on sacrum, pygostyle on pygostyle, sternum and thoracic_spine on root (the
// trunk). When the cycle lacks that joint (a rig built without the girdle, a cycle of the wing alone) the bone rides on
// the joint's nearest ancestor in the rig hierarchy (docs/rig.md) that the cycle has.
#pragma once

#include <cstddef>
#include <string>

#include "core/tri_mesh.h"
#include "motion/motion_cycle.h"

namespace ivorybill::motion {

// The rig joint that carries `bone` by design; "" for a name the rig stage never writes.
std::string bone_rig_joint(const std::string& bone);

struct BoneAttachment {
  std::string joint;      // the cycle joint moving the bone; "" when none (unknown name, or no ancestor present)
  int joint_index = -1;   // into cycle.joints; -1 with joint ""
  bool fallback = false;  // the bone's own joint is absent and an ancestor moves it
  std::string note;       // what happened, for the caller's warning ("" when the bone's own joint moves it)
};
BoneAttachment attach_bone(const std::string& bone, const MotionCycle& cycle);

// rest_mesh (mm LPS, in the rig's rest pose) moved rigidly with joint `joint` to frame `frame`:
// p' = W_j(frame) * inverse(W_j(rest)) * p, each transform taken as its rigid part (nearest rotation) so a
// stretched joint never shears a bone. InvalidInputError for a frame or joint out of range.
TriMesh moved_bone(const TriMesh& rest_mesh, const MotionCycle& cycle, std::size_t frame, std::size_t joint);

}  // namespace ivorybill::motion
