// Articular patches: the surface points of a separated bone that face an adjacent bone (the contact
// region of a joint), the input of the sphere / ellipsoid / hinge fits.
//
// Surface points are the voxel faces of the bone's mask: for every voxel of the bone with a 6-neighbour
// outside it, the midpoint between the two voxel centres (mm, LPS). That is where a half-maximum
// threshold puts the boundary to within the voxel quantisation, without a biased inward or outward shift
// that voxel centres would give (half a voxel, as large as a condyle's curvature signal at 1 mm voxels).
// Distances between point sets use a uniform hash grid (cell = the query distance), exact within it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "rig/bone_separation.h"

namespace ivorybill::rig {

// Face-midpoint surface points (mm LPS) of the voxels labelled `label` in `labels`; faces on the image
// border count as surface. Empty when no voxel has the label. With `cut`, per point whether its face lies against
// another bone's label (a cut face) rather than the background: where bones touch without a visible joint space, the
// separation drew that boundary, and it follows the cut, not the bone.
std::vector<glm::dvec3> bone_surface_points(const LabelMap& labels, std::uint8_t label,
                                            std::vector<bool>* cut = nullptr);
// The same for a separated bone, scanning only its bounding box.
std::vector<glm::dvec3> bone_surface_points(const LabelMap& labels, const SeparatedBone& bone);

// The points of `points` within `max_distance_mm` (> 0) of at least one point of `others`, in their order.
std::vector<glm::dvec3> points_near(const std::vector<glm::dvec3>& points, const std::vector<glm::dvec3>& others,
                                    double max_distance_mm);

struct ArticularPatchOptions {
  double contact_mm = 4.0;  // a surface point within this distance of the adjacent bone's surface faces it
  // The contact region grown over the bone's own surface by this much (0: none): the phantom's humeral
  // head touches the glenoid only on a narrow cap, too small for an ellipsoid; the articular surface is
  // the head around it.
  double grow_mm = 0.0;
  // Only contact points within this distance of the joint's location (0: no limit). The location is the
  // midpoint of the closest pair of bone ends (centroid +- main_axis * length / 2) of a fitted and an
  // adjacent bone: in a folded wing the forearm's shaft lies along the humerus's, and their side-by-side
  // contact is no articular surface.
  double end_radius_mm = 0.0;
  std::string validate() const;  // "" or what is wrong
};

struct ArticularPatch {
  std::vector<glm::dvec3> points;       // mm LPS, on the surfaces of `bones`
  std::vector<std::string> bones_used;  // the fitted bones found in the separation
  std::vector<std::string> adjacent_used;
  glm::dvec3 joint_location{0.0};  // mm LPS, when end_radius_mm > 0
  std::vector<bool> cut;           // an end cap's (joint_centres.h): per point, a cut face (bone_surface_points)
  std::string reason;  // "" when points were found, else what was missing ("l_humerus not found in the bone mask")
  bool found() const { return reason.empty(); }
};

// The surface points of the bones named `bones` (their union) within contact_mm of the surfaces of the
// bones named `adjacent`, near the bones' closest ends (end_radius_mm), grown by grow_mm. A bone name missing from
// `separation` is skipped when another of its list is present; when none of a list is present, or no point is in
// contact, `reason` says so. ConfigError for invalid options.
ArticularPatch articular_patch(const BoneSeparationResult& separation, const std::vector<std::string>& bones,
                               const std::vector<std::string>& adjacent, const ArticularPatchOptions& options = {});

}  // namespace ivorybill::rig
