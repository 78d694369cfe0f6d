// Joint centres placed by rules where no articular surface can be fitted: the five neck joints and the head,
// the sacrum and the tail's base, the hand's digit joints, the legs' joints, and the rig's end sites (bill,
// tail, wing and toe tips, the girdle's far ends). The vertebrae's, digits' and toes' articular surfaces are
// below a 1 mm scan's resolution, and a bird's 14-15 cervical vertebrae stand behind the thesis rig's five
// neck joints anyway; so each joint is placed by a rule, with an sd that says how far the rule may be off.
// The shoulder, elbow and wrist are fitted instead (joint_centres.h) and combined with the second pose.
//
//  - Neck as one bone ("neck", vertebral_column.h): its centreline from the geodesic levels. neck_1 where it
//    meets the thoracic spine, head at the anterior end's cap (one neck radius in from the tip, the centre of
//    the rounded end, where the occipital condyle sits), neck_2 ... neck_5 at equal arc lengths between, as
//    a spline chain spaces its joints. sd along the neck: the spacing / sqrt(12) (the true joint may lie
//    anywhere within half a spacing), across it half a level step.
//  - Neck as separate cervical_1 ... cervical_N: each joint where two consecutive bones meet (the thoracic
//    spine and cervical_1, ..., cervical_N and the skull).
//  - sacrum: the synsacrum's cross-section level with the hips along its own long axis (the pelvis, fused with
//    it, turns about the hip axis); without a hip, where the thoracic spine meets the synsacrum.
//  - Where two bones meet (tail_base: synsacrum and pygostyle; digit: carpometacarpus and major digit; hip:
//    synsacrum and femur; ankle: tibiotarsus and tarsometatarsus): the mean of the midpoints of their mutually
//    closest voxel pairs within one voxel of their closest distance, sd the spread of those midpoints and half
//    the gap; for the digit, hip and ankle also the thinner bone's radius (the centre lies inside a condyle,
//    not on the surface where the bones meet). Across a gap wider than two voxels and a voxel diagonal (free
//    caudal vertebrae, cartilage, a hip socket's space below the resolution) the child's end cap is taken
//    instead: the centroid of its voxels within a radius of its extreme toward the parent, sd that radius. The
//    child must meet the parent with one of its ends (its outer quarters along its main axis): a meeting at its
//    middle is reported, not placed.
//  - alula: the alular digit's end cap toward the hand's wrist end (it lies along the hand's leading edge,
//    touching it over its length).
//  - knee: the femur's end cap away from the synsacrum (its distal condyles, where the hinge axis runs, as the
//    elbow's end-cap sphere), when it lies within max_knee_gap_mm of the tibiotarsus's proximal end cap; else
//    that proximal end cap, sd its radius twice over (the knee's centre lies a condyle's radius beyond it).
//  - foot: the tarsometatarsus's end cap away from the tibiotarsus (the toes rarely separate).
//  - End sites: the bone's extreme voxel away from its parent joint (the scapula's posterior one, the
//    coracoid's toward the sternum), sd two voxels along that direction: a tapering tip is lost from the mask
//    where it is thinner than about a voxel (sample phantom: the bill tip 4.9 mm short, the pygostyle's
//    blunt end 1.5 mm). A bone under 3 voxels long has no tip at the resolution.
// Every estimate carries the voxel-quantisation variance (spacing^2 / 12) besides the rule's own.
// Units: mm, LPS.
#pragma once

#include <string>
#include <vector>

#include "rig/bone_separation.h"
#include "rig/centre_estimate.h"

namespace ivorybill::rig {

struct RuleJointOptions {
  int neck_joints = 5;     // rig joints neck_1 ... neck_N along the neck (thesis rig: 5)
  int cervical_count = 5;  // separate vertebrae the separation names cervical_1 ... cervical_N
  // A femur, tibiotarsus or tarsometatarsus shorter than this fraction of the body length is a fragment of
  // the hollow shaft: the leg joints on it are not placed (as wing_plausibility.h does for the wing).
  double min_long_bone_fraction = 0.05;
  // The femur's distal end cap is the knee only within this distance (mm) of the tibiotarsus's proximal end;
  // farther, the femur's distal part is missing from the mask and the tibiotarsus's end stands in.
  double max_knee_gap_mm = 8.0;
};

// One estimate per joint, axial first (neck_1 ... neck_N, head, sacrum, tail_base, bill_tip, tail_tip,
// furcula_apex), then per side l_, r_ (digit, wingtip, alula, coracoid_foot, scapula_tip, hip,
// knee, ankle, foot, toe_1_tip ... toe_4_tip). Missing bones give unidentifiable estimates with the reason
// ("l_knee: l_tibiotarsus not found in the bone mask"). `method` names the rule.
std::vector<CentreEstimate> rule_joint_centres(const BoneSeparationResult& separation,
                                               const RuleJointOptions& options = {});

}  // namespace ivorybill::rig
