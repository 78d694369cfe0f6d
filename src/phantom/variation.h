// The phantom family: one specimen's anatomy varied the way real specimens differ from each other and from the
// bundled phantom — bone proportions and thicknesses, joint spaces from none to half a millimetre, a forearm whose
// radius and ulna are one piece, hollow, marrow-filled or solid long bones, bone density, wing and leg angles, one
// wing posed differently from the other, and the scan's voxel size. Every variant keeps its exact truth: the
// specimen is built from the varied rig, and the truth document records the variation and the joint spaces it
// produced (docs/phantom.md, "The phantom family").
//
// A Variation is drawn from a seed (`draw_variation`) or read from JSON (`Variation::from_json`, range-checked);
// the default Variation is the bundled specimen unchanged.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "phantom/pose.h"

namespace ivorybill::phantom {

// What fills the long bones of the limbs (humerus, radius, ulna, carpometacarpus, femur, tibiotarsus,
// tarsometatarsus). as_built: the bundled specimen's (a pneumatized humerus, marrow elsewhere).
enum class BoneInterior { as_built, hollow, marrow, solid };
std::string to_string(BoneInterior b);
BoneInterior parse_bone_interior(const std::string& s);  // throws ConfigError listing allowed values

struct WingVariation {
  double humerus_scale = 1.0;    // length of the humerus (shoulder -> elbow), relative to the bundled 66 mm
  double forearm_scale = 1.0;    // radius and ulna, relative to 70 / 72 mm
  double hand_scale = 1.0;       // carpometacarpus and digits, relative to 37 / 20 mm
  glm::dvec3 shoulder_deg{0.0};  // extra rotation of the humerus about its own x, y, z axes, degrees
  double elbow_deg = 0.0;        // extra flexion about the elbow's hinge axis, degrees (+ opens the tucked fold)
  double wrist_deg = 0.0;        // extra flexion about the wrist's axis, degrees
  std::optional<Pose> pose;      // this wing's pose when it differs from the specimen's (an asymmetric specimen)
};

struct LegVariation {
  double femur_scale = 1.0, tibiotarsus_scale = 1.0, tarsometatarsus_scale = 1.0;  // relative to 38 / 58 / 30 mm
  double hip_deg = 0.0, knee_deg = 0.0, ankle_deg = 0.0;  // extra flexion in the leg's sagittal plane, degrees
};

struct Variation {
  std::uint64_t seed = 0;             // the seed it was drawn from (0: given explicitly or none)
  double size_scale = 1.0;            // the whole specimen (a smaller or larger bird)
  double bone_thickness_scale = 1.0;  // radii of the limb bones
  double cortex_scale = 1.0;          // cortical thickness of hollow bones
  BoneInterior interior = BoneInterior::as_built;
  double bone_hu = 1000.0;               // CT value of bone material, HU (mineral density differs between specimens)
  std::optional<double> joint_space_mm;  // gap at shoulders, elbows and wrists; none: as built (0.4 ... 2.5 mm)
  bool fused_forearm = false;            // radius and ulna joined along the shaft (one piece at any resolution)
  WingVariation left_wing, right_wing;
  LegVariation left_leg, right_leg;
  std::optional<double> voxel_mm;  // in-plane voxel size; none: the preset's grid
  double slice_ratio = 1.0;        // slice spacing / in-plane voxel size (CT slices are often thicker)

  const WingVariation& wing(int side) const { return side > 0 ? left_wing : right_wing; }
  const LegVariation& leg(int side) const { return side > 0 ? left_leg : right_leg; }
  Pose wing_pose(int side, Pose specimen_pose) const { return wing(side).pose.value_or(specimen_pose); }
  bool asymmetric_pose(Pose specimen_pose) const { return wing_pose(1, specimen_pose) != wing_pose(-1, specimen_pose); }

  std::string validate() const;  // "" when valid, else the field, its value and the allowed range
  nlohmann::json to_json() const;
  // Fields absent from `j` keep their defaults; throws ConfigError naming `where`, the field, the value and the range.
  static Variation from_json(const nlohmann::json& j, const std::string& where);
};

// The ranges a drawn variation stays within (and from_json accepts), in one place for docs and tests.
struct VariationRanges {
  static constexpr double min_scale = 0.8, max_scale = 1.2;  // proportions and thicknesses: +-20 %
  static constexpr double min_size = 0.7, max_size = 1.3;    // whole specimen
  static constexpr double max_joint_space_mm = 0.5;          // 0 ... 0.5 mm
  static constexpr double max_shoulder_deg = 15.0, max_fold_deg = 20.0, max_leg_deg = 15.0;
  static constexpr double min_bone_hu = 600.0, max_bone_hu = 1600.0;
  static constexpr double min_voxel_mm = 0.3, max_voxel_mm = 1.2;
  static constexpr double min_slice_ratio = 1.0, max_slice_ratio = 2.0;
};

// A variation of a specimen in `pose` drawn from `seed` (!= 0): every field uniformly within its range, the interior
// one of the four kinds, a fused forearm one time in four, no joint space one time in four, one wing in the other
// pose one time in three,
// the voxel size between `min_voxel_mm` and `max_voxel_mm` (a subset of the family's range, so tests can stay cheap).
// The same seed gives the same variation on every platform (its own generator, not <random>'s distributions).
Variation draw_variation(std::uint64_t seed, Pose pose, double min_voxel_mm = VariationRanges::min_voxel_mm,
                         double max_voxel_mm = VariationRanges::max_voxel_mm);

}  // namespace ivorybill::phantom
