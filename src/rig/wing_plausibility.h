// A last check on a wing's fitted centres: a humerus or radius between them shorter than a twentieth of the body
// is no bone, and the pieces named on that wing are not what they are named. The naming rules work on position,
// size and gaps; when noise splits a bone differently they can name a fragment for a bone, and the fits then give
// confident centres in the wrong place (noise seed 5 of the sample phantom, before the scapula was sought along the
// vertebral column: a coracoid fragment taken for the humerus put the elbow 0.2 mm from the shoulder and 64 mm
// from the truth, with an sd of 1.3 mm).
#pragma once

#include <string>
#include <vector>

#include "rig/centre_estimate.h"

namespace ivorybill::rig {

// The sample phantom's humerus and radius are a third of its body length; a hummingbird's humerus, the shortest
// among birds, about a thirteenth.
inline constexpr double min_wing_bone_fraction = 0.05;

// Per wing (l_, r_): shoulder -> elbow (humerus) and elbow -> wrist (radius) between the identifiable centres of
// `centres` (found by CentreEstimate::joint). At the first span shorter than min_wing_bone_fraction of
// body_length_mm, both its ends (fitted on the bone in doubt) and the joints after it on the wing are made
// unidentifiable, with a reason naming the span; returns one warning per wing withdrawn.
std::vector<std::string> withdraw_implausible_wings(const std::vector<CentreEstimate*>& centres, double body_length_mm);

}  // namespace ivorybill::rig
