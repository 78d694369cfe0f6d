// Repair of a triangle mesh (mm, LPS) into an animation mesh: one closed, manifold, outward-oriented,
// self-intersection-free surface per solid, as Blender/Maya skinning and TetGen expect. CGAL Polygon Mesh
// Processing does the work (only mesh_repair.cpp includes CGAL, so this header is cheap).
//
// Order of operations (each one counted in RepairReport; after each one the loss guard of
// RepairOptions::max_lost_fraction checks that the mesh did not lose most of itself):
//   1. polygon soup: merge coincident vertices (duplicated seams, STL soups), drop degenerate triangles
//      (a repeated vertex) and duplicated triangles;
//   2. orient the soup consistently, splitting non-manifold vertices (pinch points) where needed, and move
//      the split copies apart by 1 % of their fan's size (coincident, they would touch: an intersection);
//   3. build a halfedge mesh; stitch remaining borders; remove zero-area (collinear) triangles;
//   4. fill holes (triangulate each border cycle); remove components that bound no volume (or too little);
//   5. remove self-intersections group by group (the components that intersect each other or themselves;
//      the rest is not touched): autorefine and drop the inner patches (the union of two overlapping bones:
//      experimental::autorefine_and_remove_self_intersections), then for what is left CGAL's local
//      remove-and-fill (experimental::remove_self_intersections), genus-preserving and, where that leaves
//      intersections or costs more volume, not (a crossed thin bridge is cut and capped; counted in
//      groups_topology_changed). A method's result is kept only if the
//      group stays closed and keeps more than 1 - max_lost_fraction of its area and volume (autorefine can
//      drop a whole body at a local fold);
//   6. orient every component to bound a volume (outer shells outward, cavities inward).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct RepairOptions {
  bool fill_holes = true;
  // Holes with more border edges are left open (a crop plane cut through the specimen is not a hole to
  // patch by accident); 0 = no limit.
  std::int64_t max_hole_edges = 0;
  bool remove_self_intersections = true;
  // Components that bound no volume are removed always: flat "pillows" (two triangles back to back) and
  // slivers that decimation leaves of a speck, |V| <= 1e-6 A^1.5. Components with |V| below this are
  // removed as well (mm^3; 0 = only the flat ones).
  double min_component_volume_mm3 = 0.0;
  // Loss guard: throw InvalidInputError when one step, or the repair as a whole, removes more than this
  // fraction of the surface area (or, between closed meshes, of the enclosed volume, summed as |volume| per
  // component) beyond what the small-component rule above removed. Legitimate losses are far smaller: the
  // union of two balls of radius R at distance R loses 25 % of their area (2 caps of 2 pi R h, h = R/2, of 8 pi R^2)
  // and 16 % of their summed volume; hole filling and welding lose none. 1 = never throw.
  double max_lost_fraction = 0.5;
  // Throw InvalidInputError when the result is not closed, manifold, oriented and self-intersection
  // free. Off: return whatever was reached, with the flags saying what is wrong.
  bool require_valid = true;

  std::string validate() const;
};

struct RepairReport {
  std::int64_t triangles_before = 0, vertices_before = 0;
  std::int64_t triangles_after = 0, vertices_after = 0;
  std::int64_t merged_vertices = 0;               // coincident positions welded (soup)
  std::int64_t degenerate_triangles_removed = 0;  // repeated index, duplicated triangle or zero area
  std::int64_t faces_reoriented = 0;              // triangles flipped to agree with their neighbours
  std::int64_t non_manifold_vertices_split = 0;   // vertices duplicated to separate fans
  std::int64_t pinch_vertices_separated = 0;      // split copies moved 1 % toward their fan so fans do not touch
  std::int64_t borders_stitched = 0;              // halfedge pairs stitched
  std::int64_t holes_filled = 0;
  std::int64_t hole_triangles_added = 0;
  std::int64_t holes_left_open = 0;                 // larger than max_hole_edges, or triangulation failed
  std::int64_t components_removed = 0;              // flat, or below min_component_volume_mm3
  double removed_volume_mm3 = 0.0;                  // sum of their |volume|
  std::int64_t self_intersecting_pairs_before = 0;  // after steps 1-4
  std::int64_t self_intersecting_pairs_after = 0;
  std::string self_intersection_method;  // "none", "autorefine", "remove_and_fill", "autorefine+remove_and_fill"
  std::int64_t self_intersecting_groups = 0;  // groups of components intersecting each other or themselves
  // Components joined into one solid by the union (autorefine): components entering the groups minus
  // components leaving them (0 when no bones were merged).
  std::int64_t components_merged = 0;
  // Groups whose local repair did not keep the genus (a crossed one-voxel bridge cut, its ends capped).
  std::int64_t groups_topology_changed = 0;
  std::int64_t components_reversed = 0;  // whole components flipped by orient_to_bound_a_volume
  bool closed = false;
  bool manifold = false;
  bool oriented = false;  // consistently, with outer shells bounding positive volume
  bool self_intersection_free = false;
  double volume_before_mm3 = 0.0, volume_after_mm3 = 0.0;  // signed enclosed volumes
  double seconds = 0.0;

  bool valid() const { return closed && manifold && oriented && self_intersection_free; }
  std::string problems() const;  // "not closed (3 border edges), self-intersecting (12 face pairs)", or empty
  nlohmann::json to_json() const;
};

struct RepairResult {
  TriMesh mesh;
  RepairReport report;
};

// ConfigError on invalid options; InvalidInputError for an empty mesh, an index out of range, a step that
// lost more than max_lost_fraction (the message names the step, the quantity and both values), or (with
// require_valid) a mesh CGAL cannot make valid — the message lists what remains wrong and no mesh is returned.
RepairResult repair_mesh(const TriMesh& mesh, const RepairOptions& options = {}, const ProgressCallback& progress = {});

// Number of face pairs whose triangles intersect other than at a shared vertex or edge
// (CGAL::Polygon_mesh_processing::self_intersections), after welding coincident vertices.
// InvalidInputError when the triangles do not form an orientable surface (repair_mesh first).
std::int64_t count_self_intersections(const TriMesh& mesh);

}  // namespace ivorybill::surface
