// The asymmetry picture of the symmetry stage: a surface coloured by the distance of each vertex to the
// surface's mirror image, neutral grey where the two sides agree (below the threshold) and a yellow-to-red
// ramp where they disagree, with the symmetry plane's trace drawn as a dashed line and the disagreeing
// regions numbered at their centroids and listed in a legend. Camera, framing, lights, orientation words
// and scale bar are those of the other surface renders (render_scene.h).
// Needs an X display (ensure_display() is called here); see headless_display.h.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/plane.h"
#include "core/tri_mesh.h"
#include "qa/mesh_render.h"

namespace ivorybill::qa {

struct AsymmetryMark {
  glm::dvec3 centroid_mm{0.0};  // where the region's number is drawn
  std::string legend;           // its legend line, after the number
};

struct AsymmetryRenderOptions {
  RenderOptions render;          // size, view (dorsal by default), specimen axes, title
  double threshold_mm = 1.0;     // distances up to this are "agree" (grey)
  double max_mm = 0.0;           // top of the colour ramp; 0: the 99th percentile, at least twice the threshold
  std::string legend;            // a line under the title (e.g. the inlier figures)
  std::string validate() const;  // "" or what is wrong
};

struct AsymmetryRenderResult {
  double max_mm = 0.0;       // the colour range used
  bool plane_drawn = false;  // the plane's trace crosses the picture
  double mm_per_px = 0.0;
  double seconds = 0.0;
};

// The colour of a distance: grey below the threshold, then yellow (threshold) to dark red (max_mm).
glm::dvec3 asymmetry_colour(double distance_mm, double threshold_mm, double max_mm);

// distance_mm: one value per vertex. Writes `png` atomically. NothingToRenderError for an empty mesh,
// InvalidInputError when the sizes differ or a value is not finite, ConfigError for bad options, and what
// render_meshes_png throws.
AsymmetryRenderResult render_asymmetry_png(const TriMesh& mesh, const std::vector<double>& distance_mm,
                                           const Plane& plane, const std::vector<AsymmetryMark>& marks,
                                           const AsymmetryRenderOptions& options, const std::filesystem::path& png);

}  // namespace ivorybill::qa
