// The woodpecker-like specimen: a rig (joints in a hierarchy, rotations per pose) and the solid parts
// attached to it, built in the bird's body frame and placed in the scan's LPS frame.
//
// Body frame (mm): x anterior, y the bird's left, z dorsal. It maps to LPS as
//   anterior -> +z (S), left -> +x (L), dorsal -> +y (P)
// (a rotation, det +1), then the specimen is shifted so that the scan centre is at `centre_lps`.
// Proportions: docs/references.md "Wing bone lengths" (Ivory-billed humerus 66, radius 70,
// carpometacarpus 37 mm [E], from Gatesy & Middleton 1997) and the thesis anatomy notes cited in specimen.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "phantom/model.h"
#include "phantom/pose.h"
#include "phantom/variation.h"

namespace ivorybill::phantom {

struct SpecimenOptions {
  Pose pose = Pose::tucked;
  bool feathers = false;
  bool metal = false;
  double scale = 1.0;          // uniform scale of the whole rig and its solids
  double shell_scale = 1.0;    // scale of the cortical thicknesses (kept apart so a scaled-down
                               // specimen can keep resolvable shells)
  glm::dvec3 centre_lps{0.0};  // where the body-frame origin goes, mm LPS
  Variation variation;         // the bundled specimen when default
};

struct JointTruth {
  std::string name;
  int parent = -1;           // index into joints, -1 for the root
  glm::dvec3 centre{0.0};    // mm, LPS
  bool articulation = true;  // false for end sites (bone tips that are not joints)
};

// The gap left between two bones that meet at a joint (the joint space), as built.
struct JointSpaceTruth {
  std::string joint, proximal_bone, distal_bone;
  double gap_mm = 0.0;  // < 0: the bones overlap (one piece at any resolution)
};

struct BoneTruth {
  int id = 0;  // >= 1, value in the bones label map
  std::string name;
  int proximal_joint = -1;
  int distal_joint = -1;     // -1: a plate/girdle bone with no length defined
  double length_mm = 0.0;    // |distal - proximal| joint centres
  double cortical_mm = 0.0;  // 0 = solid
  bool pneumatic = false;    // cavity holds air
  bool long_bone = false;    // a tube measured by its extent in tests (limb long bones)
};

struct FeatherTruth {
  std::string name;                // e.g. "l_remex_07", "rectrix_03"
  std::string kind;                // "remex" or "rectrix"
  int index = 0;                   // remiges 1..21 from the body outward (thesis ch. 6); rectrices 1..12
  std::string bone;                // the bone it moves with
  glm::dvec3 root{0.0}, tip{0.0};  // mm, LPS
  double length_mm = 0.0, vane_width_mm = 0.0, vane_thickness_mm = 0.0;
};

struct PelletTruth {
  bool present = false;
  glm::dvec3 centre{0.0};  // mm LPS
  double radius_mm = 0.0;
};

struct Specimen {
  std::vector<JointTruth> joints;
  std::vector<BoneTruth> bones;
  std::vector<Part> parts;
  std::vector<FeatherTruth> feathers;
  PelletTruth pellet;
  std::vector<JointSpaceTruth> joint_spaces;  // shoulders, elbows and wrists
  glm::dmat3 body_to_lps{1.0};                // columns: anterior, left, dorsal in LPS
};

Specimen build_specimen(const SpecimenOptions& options);

}  // namespace ivorybill::phantom
