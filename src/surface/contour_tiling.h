// Contour tiling (thesis 4.2.1): a second surface method beside isosurfaces. The field is cut into axial
// slices (constant voxel index k); each slice's contours (slice_contours.h) are matched with the next
// slice's (contour_correspondence.h) and every matched group is tiled by the minimum-area triangulation of
// Fuchs, Kedem & Uselton (1977, "Optimal surface reconstruction from planar contours") as a dynamic
// programme on the two cyclic vertex sequences. Branching (one contour meeting several, or many-to-many)
// follows Christiansen & Sederberg (1978, "Conversion of complex contour line definitions into polygonal
// element mosaics"): the contours of a side are joined by bridges (a there-and-back edge between their
// closest vertices) into one composite contour, so each group is again one tiling and the result stays
// closed. A contour with no partner is closed by an end cap: the planar polygon with its holes,
// triangulated (constrained Delaunay), lifted off the slice towards the neighbouring slice to where the
// field crosses the isovalue between them (a short wall joins it to the contour), so caps sit where the
// isosurface ends instead of on the last slice.
//
// Use the same field as the isosurface (volume::edit_surface_field on the HU volume) and its isovalue.
// Output: TriMesh in mm, LPS (origin, spacing and direction applied; anisotropic slice spacing is fine),
// triangles counter-clockwise seen from outside (normals towards lower HU, as extract_isosurface). Closed
// by construction (every contour edge is used once from above and once from below, by a tiling or a cap).
// Manifold: the tiling programme refuses a spanning edge twice (bridge ends are visited twice by a
// composite), falling back to the unrestricted optimum only when no such path exists; edge- and
// vertex-manifold on every test shape, on 1500 random capsule unions and on the phantom's skin and
// skeleton. Not guaranteed free of self-intersections: a bridge or a cap can cut through a neighbouring
// contour's tiling where shapes change a lot between slices. Voxels outside the grid count as below the
// isovalue, so the surface is closed at the volume's border too (flying edges leaves it open there).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"
#include "core/tri_mesh.h"
#include "surface/smoothing.h"

namespace ivorybill::surface {

struct ContourTilingOptions {
  // A slice with more contours than this is an InvalidInputError (a mask broken into dust); 1..1e7.
  int max_contours_per_slice = 2000;
  // Band of the tiling programme: only cells within band_vertices (>= 1) of the greedy path (Christiansen's
  // shorter-diagonal rule) are considered. Adjacent slices' contours are nearly the same curve, so the
  // minimum-area path stays near the greedy one; the band makes the programme O((m + n) * band) instead of
  // O(m * n). Pairs with m * n up to full_programme_max_cells get the full table.
  int band_vertices = 8;
  std::int64_t full_programme_max_cells = 20000;  // >= 0
  // Composite contours (branching) differ from their partner far more, and the greedy path through a
  // bridge can go badly wrong (on random capsule unions the banded programme left p95 errors of 1.4 mm
  // where the full one gives 0.3 mm), so branching groups get the full table up to this size (>= 0), and a
  // band four times as wide above it (the skin's large composites: the full table there cost 50 % more
  // time for no measurable gain).
  std::int64_t branching_full_programme_max_cells = 40000;
  // End caps lifted to the estimated crossing between slices (true) or left on the slice (false).
  bool lift_caps = true;
  // Surface fitting after tiling: windowed-sinc smoothing (smoothing.h). Off by default because the
  // skin_surface / skeleton_surface stages smooth every mesh themselves.
  bool smooth = false;
  SmoothingOptions smoothing;

  std::string validate() const;  // empty when valid, else what is wrong
};

struct ContourTilingResult {
  TriMesh mesh;                   // mm LPS, outward CCW
  std::int64_t slices = 0;        // slices with at least one contour
  std::int64_t contours = 0;      // all contours, holes included
  std::int64_t holes = 0;         // contours with material outside (clockwise)
  std::int64_t tiled_groups = 0;  // groups of corresponding contours tiled between two slices
  std::int64_t branchings = 0;    // tiled groups with more than one contour on a side
  std::int64_t bridges = 0;       // bridges added to make composite contours
  std::int64_t caps = 0;          // end caps (polygons with their holes)
  double seconds = 0.0;           // wall-clock time of the whole tiling (smoothing included)

  nlohmann::json to_json() const;  // the counts, seconds and triangles/vertices
};

// ConfigError on invalid options; InvalidInputError when the volume is empty, the isovalue selects no
// contour on any slice, or a slice has more than max_contours_per_slice contours; CancelledError when
// `progress` asks to stop.
ContourTilingResult contour_tiling(const Volume& field, double isovalue_hu, const ContourTilingOptions& options = {},
                                   const ProgressCallback& progress = {});

// The mesh of contour_tiling.
TriMesh contour_tiling_surface(const Volume& field, double isovalue_hu, const ContourTilingOptions& options = {},
                               const ProgressCallback& progress = {});

}  // namespace ivorybill::surface
