// The skeleton rig of thesis ch. 5 built from named joint centres: hierarchy, rest frames, anatomical
// limits, mirroring of one side onto the other, and rig.json (schema in docs/rig.md).
//
// Frames: mm, LPS. Each rig joint has an orthonormal right-handed frame: X toward its aim (the next joint
// along its bone), Z the specimen's dorsal axis orthonormalised against X (the anterior axis stands in when
// X is within ~8 degrees of dorsal/ventral), Y = Z x X. Rest transforms are 4x4 (glm, column-major in
// memory): rest_world maps joint-local coordinates to LPS mm; rest_local = inverse(parent rest_world) *
// rest_world (rest_world for the root).
// Limits are rotation ranges (degrees) about the joint's own local X, Y, Z axes, measured from the rest pose.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/plane.h"

namespace ivorybill::rig {

// The specimen's body axes in LPS (unit vectors; anterior x left = dorsal is checked to within 1e-6).
struct SpecimenAxes {
  glm::dvec3 anterior{0.0, 0.0, 1.0};
  glm::dvec3 left{1.0, 0.0, 0.0};
  glm::dvec3 dorsal{0.0, 1.0, 0.0};
};

struct AngleRange {
  double min_deg = 0.0;
  double max_deg = 0.0;
  bool operator==(const AngleRange&) const = default;
};

struct RigJoint {
  std::string name;            // e.g. "l_shoulder", "l_arm_turn", "neck_3"
  std::string parent;          // "" for the root
  std::string aim;             // rig joint X points at; "" when X is inherited (end of a chain) or body-fixed
  glm::dvec3 centre{0.0};      // mm LPS
  glm::dmat4 rest_local{1.0};  // parent-relative rest transform
  glm::dmat4 rest_world{1.0};  // joint-local -> LPS mm
  std::array<AngleRange, 3> limits_deg{};  // about local X (long-axis twist), Y, Z
  std::string source;                      // how the centre was made from the input names, e.g. "l_elbow",
                                           // "midpoint(l_shoulder,l_elbow)"
  std::string limits_source;               // citation of the limits ([Q] quoted source or [E] estimate)
  glm::dvec3 x_axis() const { return glm::dvec3(rest_world[0]); }
  glm::dvec3 y_axis() const { return glm::dvec3(rest_world[1]); }
  glm::dvec3 z_axis() const { return glm::dvec3(rest_world[2]); }
  bool operator==(const RigJoint&) const = default;
};

struct Rig {
  std::vector<RigJoint> joints;  // parents before children
  SpecimenAxes axes;
  std::vector<std::string> warnings;                     // joints omitted, limits widened to contain the rest pose
  int index(const std::string& name) const;              // -1 if absent
  const RigJoint& joint(const std::string& name) const;  // throws InvalidInputError if absent
};

struct RigBuildOptions {
  // false (default): a missing required input joint is an InvalidInputError naming it and the rig joints
  // that need it. true: those rig joints are left out with their subtrees and a warning is recorded.
  bool omit_missing = false;
};

// centres: input joint names as in the phantom (root, sacrum, tail_base, neck_1..neck_5, head,
// l_/r_shoulder, _elbow, _wrist, _digit, _alula, _hip, _knee, _ankle, _foot; optional end sites tail_tip,
// bill_tip, furcula_apex, _coracoid_foot, _scapula_tip, _wingtip, _alula_tip, _toe_1.._toe_4_tip), mm LPS.
// Unknown names are ignored. Throws InvalidInputError for non-finite centres, bad axes, coincident aims.
Rig build_rig(const std::map<std::string, glm::dvec3>& centres, const SpecimenAxes& axes,
              const RigBuildOptions& options = {});

enum class Side { left, right };

// Replaces the joints of the side opposite from_side by the mirror images, through `mirror`, of from_side's
// joints (names l_ <-> r_): centres reflected; frames reflected in X and Z with Y recomputed as Z x X so
// they stay right-handed; X and Z limits negated and swapped (a reflection reverses those rotation senses),
// Y limits kept. Midline joints are unchanged; rest_local is recomputed everywhere.
Rig mirror_rig_side(const Rig& rig, const Plane& mirror, Side from_side);

nlohmann::json rig_to_json(const Rig& rig);
// Throws InvalidInputError naming the field when the document is malformed.
Rig rig_from_json(const nlohmann::json& j);

}  // namespace ivorybill::rig
