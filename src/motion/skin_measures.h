// What the QA of a moving skin measures: the enclosed volume, the area of the skin's cross-section by a plane
// near a joint, triangles that turn inside out, and how many points of another surface (the bone meshes) lie
// outside the skin. Positions are a deformed copy of a mesh's vertices (same triangles), mm.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include <nlohmann/json.hpp>

#include "core/tri_mesh.h"
#include "motion/motion_cycle.h"
#include "motion/skin_binding.h"

namespace ivorybill::motion {

// Signed enclosed volume (mm^3) of a closed, outward-oriented surface (divergence theorem).
double enclosed_volume_mm3(const std::vector<glm::dvec3>& positions, const TriMesh& topology);

// The area (mm^2) of the skin's section by the plane through `centre` with normal `normal`, counting only the
// section's edges within `radius_mm` of `centre` (the wing's section, not the body's further along the plane):
// the shoelace sum of the oriented segments where the triangles cross the plane, about `centre`.
double cross_section_area_mm2(const std::vector<glm::dvec3>& positions, const TriMesh& topology,
                              const glm::dvec3& centre, const glm::dvec3& normal, double radius_mm);

// Triangles whose normal turned by more than 90 degrees from its rest direction after the rigid motion
// `rest_to_frame` of their vertices' dominant joint; rotations[v] is that joint's rotation for vertex v.
std::size_t inverted_triangles(const TriMesh& rest, const std::vector<glm::dvec3>& positions,
                               const std::vector<glm::dmat3>& rotations);

// The fraction of `points` outside the closed surface (generalised winding number below 0.5).
double fraction_outside(const std::vector<glm::dvec3>& points, const std::vector<glm::dvec3>& positions,
                        const TriMesh& topology);

// The skin over a whole cycle, as the targets ask: its enclosed volume per frame against rest, the
// wing's cross-sections at the elbow (the plane bisecting humerus and forearm) and mid-forearm (normal to the
// forearm) per side, triangles turned inside out per frame (against each triangle's first vertex's dominant joint's
// turn, and against the turn its weights blend: see skin_measures.cpp), and at `phases` evenly spaced frames the
// fraction of the bone meshes' vertices (a sample of at most `bone_points`) outside the skin, against the rest pose's.
struct SkinCycleMeasures {
  double rest_volume_mm3 = 0.0;
  std::vector<double> volume_mm3;                          // per frame
  std::map<std::string, double> rest_section_mm2;          // "l_elbow", "l_mid_forearm", "r_..."
  std::map<std::string, std::vector<double>> section_mm2;  // per frame
  std::vector<std::size_t> inverted;                       // per frame, against the dominant joint's turn
  std::vector<std::size_t> inverted_blended;               // per frame, against the vertex's blended turn
  double bone_outside_rest = 0.0;
  std::vector<std::pair<std::size_t, double>> bone_outside;  // (frame, fraction) at the sampled phases
  std::size_t bone_points = 0;
  nlohmann::json to_json() const;  // extremes and percentages of rest, per-frame series left out
};

// frames[f]: the skin's vertices at cycle frame f. bones: (cycle joint index, the bone's rest mesh) pairs.
SkinCycleMeasures measure_skin_cycle(const TriMesh& skin, const SkinBinding& binding, const MotionCycle& cycle,
                                     const std::vector<std::vector<glm::dvec3>>& frames,
                                     const std::vector<std::pair<int, const TriMesh*>>& bones, std::size_t phases = 8,
                                     std::size_t bone_points = 300);

}  // namespace ivorybill::motion
