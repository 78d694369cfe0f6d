// The bones that carry skin weight: one line segment per deforming joint, from the joint's centre along its X
// to where its bone ends, in the rest pose (mm, LPS). The bone-heat weights (skin_weights.h) measure each skin
// vertex's distance to these segments. Documented in docs/skinning.md ("Weights").
//
// Where a bone ends:
//  - a rig joint with an aim (docs/rig.md: shoulder -> arm_turn, arm_turn -> elbow, elbow -> wrist, ...) ends
//    at the aim's centre;
//  - a rig joint without one (the root, whose X is the anterior axis; the foot, aimed at a mean of toe tips)
//    runs along X as far as its farthest child reaches along X: the root's bone is the trunk's axis up to the
//    level of the neck's base; a joint whose children all sit at its centre or behind it (the foot) has none;
//  - read from a MotionCycle, which records no aims: as far as the farthest child reaches along X; a joint
//    without children ends at the nearest joint lying on its X ray (within 1 degree): the scapula at the
//    shoulder, the last patagium joint at the wrist. End sites (wingtip, tail_tip, ...) reach nothing and
//    carry no weight.
// Then:
//  - joints whose segments coincide (the elbow, ulna and radius all run from the elbow to the wrist) give one
//    bone, named for the joint the chain continues through (the end joint's parent: the ulna, which carries
//    the wrist), or else the deepest of them: the radius only slides along the ulna (+-10 deg) and the elbow
//    moves with the ulna, so the forearm's skin follows the ulna;
//  - a rigid joint (all limits 0 in the rig, or a local transform constant over the cycle) whose bone
//    continues its parent's in a straight line is merged into the parent's bone: the carpometacarpus is fixed
//    to the wrist, and the wrist's bone then spans the hand (wrist -> major digit). Merging only spares one of
//    a vertex's four influences; the motion is the same either way;
//  - segments shorter than 1e-6 mm and joints listed in `exclude` carry no weight.
// The shoulder (proximal half of the humerus) and arm_turn (distal half) stay two bones, so the humerus's
// long-axis twist fades toward the shoulder instead of wringing the shoulder's skin.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "core/tri_mesh.h"
#include "motion/motion_cycle.h"
#include "rig/rig_model.h"

namespace ivorybill::motion {

struct SkinBone {
  std::string joint;      // the rig / MotionCycle joint whose transform moves the skin bound to this bone
  glm::dvec3 start{0.0};  // mm LPS, rest pose: the joint's centre
  glm::dvec3 end{0.0};
};

struct SkinBoneOptions {
  std::vector<std::string> exclude;  // joints that carry no weight (e.g. a patagium chain bound separately)
};

// The point of bone b's segment nearest to p (b.start for a bone of zero length).
glm::dvec3 closest_on_segment(const glm::dvec3& p, const SkinBone& b);

// The trunk's bones as heat sources (docs/skinning.md, "Weights"): points spread over the surfaces of the bone
// meshes that ride on the trunk's joints, root and sacrum (bone_attachment.h: the sternum and thoracic spine,
// the synsacrum; a girdle bone too when the cycle has no girdle joints), at most `max_points` a bone, each a
// SkinBone of zero length on that joint. The trunk's segments alone are its axis: the skin of the flanks and
// the back lies 15-25 mm from them, where heat diffusion carries a raised humerus's weight over half the body.
// A point whose nearest of `segments` (the other bones) is a limb's (a joint named l_/r_ other than the girdle's
// coracoid and scapula) is left out: a wing or leg bone misnamed as a trunk bone must not tie its skin to the
// body. Meshes of other bones, or riding on no joint of the cycle, give none.
std::vector<SkinBone> trunk_surface_points(const std::vector<std::pair<std::string, const TriMesh*>>& bone_meshes,
                                           const MotionCycle& cycle, const std::vector<SkinBone>& segments,
                                           std::size_t max_points = 200);

// notes (optional) receives one line per joint that carries no bone of its own and why.
std::vector<SkinBone> skin_bones(const rig::Rig& rig, const SkinBoneOptions& options = {},
                                 std::vector<std::string>* notes = nullptr);
// From a cycle's rest pose (rest_world), rigidity from its frames. A cycle with no frames has no rigid joints.
std::vector<SkinBone> skin_bones(const MotionCycle& cycle, const SkinBoneOptions& options = {},
                                 std::vector<std::string>* notes = nullptr);

}  // namespace ivorybill::motion
