// The phantom's solid model: named parts (unions of SDF primitives) with a role, and the one rule that
// turns them into a tissue label and a bone id at any point. The rasteriser (CT and label maps) and the
// truth-volume integrator both call `PartSet::evaluate`, so the label map and the truth volumes describe
// the same solid by construction. Points are mm, LPS.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "phantom/sdf.h"

namespace ivorybill::phantom {

// Tissue labels in the label map; values are stable (they go into files).
enum class Tissue : std::uint8_t { air = 0, soft_tissue = 1, bone = 2, feather = 3, metal = 4, patagium = 5 };
inline constexpr int tissue_count = 6;
std::string to_string(Tissue t);

enum class PartRole { soft_tissue, bone, patagium, feather, metal };
std::string to_string(PartRole r);
PartRole parse_part_role(const std::string& s);  // throws InvalidInputError

// A union of primitives. d(p) = min over primitives (exact outside, a lower bound of the depth inside
// where primitives overlap; Lipschitz-1 everywhere).
struct Part {
  std::string name;
  PartRole role = PartRole::soft_tissue;
  int bone_id = 0;         // bone parts: the bone's id (1...); several parts may share one bone
  double shell_mm = 0.0;   // bone parts: cortical thickness; 0 = solid bone
  bool pneumatic = false;  // hollow bone parts: cavity holds air (pneumatized) rather than marrow
  std::vector<Primitive> primitives;
  Aabb box;  // bounds of the union (computed by finalize())

  void finalize();
  double distance(const glm::dvec3& p) const;
  // Bone material of a hollow part is the shell -t <= d <= 0: max(d, -(d + t)).
  static double material_distance(double d, double shell) { return shell > 0.0 ? std::max(d, -(d + shell)) : d; }
};

struct PointInfo {
  Tissue tissue = Tissue::air;
  std::uint8_t bone_id = 0;   // bone whose outer surface encloses the point (see PartSet), 0 = none
  bool near_surface = false;  // some part boundary (outer or cavity) lies within the query radius
  bool inside_skin = false;   // skin_distance < 0 (soft tissue, patagium, metal or bone outer surface)
  bool inside_bone = false;   // inside the outer surface of some bone part (material or cavity)
};

// Label rule, by priority: metal > bone material > pneumatic cavity (air) > soft tissue (soft parts and
// the marrow cavities of non-pneumatic bones) > patagium > feather > air. The bone id of a point is that
// of the bone whose outer surface encloses it (cortex and cavity: a bone as a solid, as a bone
// segmentation fills it), the deepest one where bones overlap, ties to the lower id; 0 outside bones.
class PartSet {
 public:
  PartSet() = default;
  explicit PartSet(std::vector<Part> parts);
  const std::vector<Part>& parts() const { return parts_; }
  const Aabb& bounds() const { return bounds_; }

  // From `in`, the parts that may be non-empty inside the ball (centre, radius): those whose distance
  // at the centre is below radius. Appended to `out`.
  void cull(std::span<const int> in, const glm::dvec3& centre, double radius, std::vector<int>& out) const;
  // Parts whose bounding boxes overlap `box`.
  void overlapping(const Aabb& box, std::vector<int>& out) const;
  // True when no candidate's boundary (outer surface or cavity wall) can cross the ball: then every
  // point of the ball has the label of its centre.
  bool uniform(std::span<const int> candidates, const glm::dvec3& centre, double radius) const;
  // The parts of `in` that can change the label, bone id or skin/bone flags somewhere in the ball
  // (centre, radius), appended to `out`; returns true when none of their boundaries crosses the ball
  // (the ball is then uniform). A part that fills the ball hides the boundaries of parts of lower
  // priority (e.g. the breast muscle inside the trunk), so interior seams cost nothing.
  bool prune(std::span<const int> in, const glm::dvec3& centre, double radius, std::vector<int>& out) const;
  PointInfo evaluate(std::span<const int> candidates, const glm::dvec3& p, double near_radius = 0.0) const;
  PointInfo evaluate(const glm::dvec3& p) const;  // all parts (slow; for point queries)

  // Skin surface: min over soft-tissue, patagium, metal parts and the outer surfaces of bone parts.
  double skin_distance(const glm::dvec3& p) const;
  // Bone material: min over bone parts of the material distance (cortical shells of hollow parts).
  double bone_distance(const glm::dvec3& p) const;
  // Bone envelope (cortex and cavity, a bone as a solid): min over bone parts of the outer distance.
  double bone_envelope_distance(const glm::dvec3& p) const;

 private:
  std::vector<Part> parts_;
  std::vector<int> all_;
  Aabb bounds_;
};

}  // namespace ivorybill::phantom
