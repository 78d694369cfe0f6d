// A surface coloured per vertex by a distance (mm) to another surface (the truth, an earlier run, the
// mirrored side), with a colour bar labelled in mm. Camera, framing, lights, orientation words and scale
// bar are those of render_meshes_png (render_scene.h), so distance maps of two runs, and a distance map
// beside the plain render, compare pixel for pixel.
//
// Colour maps are fixed, so the same distance has the same colour in every picture:
//  - all values >= 0: viridis (perceptually uniform, dark purple 0 -> yellow max);
//  - any value < 0 (signed distances): Moreland's cool-warm diverging map, blue -max -> grey 0 -> red +max.
// Values beyond the range take the end colour. Needs an X display (ensure_display() is called here).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/error.h"
#include "core/tri_mesh.h"
#include "qa/mesh_render.h"

namespace ivorybill::qa {

struct DistanceMapOptions {
  RenderOptions render;  // size, view, axes, overlays; render.title is used when `title` is empty
  // Colour range, mm: 0..max_mm (or -max_mm..+max_mm when signed). 0 = the 99th percentile of |value|, so a
  // few outliers do not wash out the picture; pass a fixed value to compare runs on one scale.
  double max_mm = 0;
  std::string title;             // top-left text; empty: render.title, else "<view> view, distance"
  std::string validate() const;  // empty when usable
};

struct DistanceMapResult {
  double max_mm = 0;        // the colour range used, mm
  double seconds = 0;       // wall time of the render and write
  bool signed_map = false;  // true: the diverging map over -max_mm..+max_mm was used
};

// The fixed colour maps, t in [0, 1] (clamped), 0..1 RGB.
glm::dvec3 viridis(double t);
glm::dvec3 cool_warm(double t);  // t = 0.5 is the centre (distance 0)

// `distance_mm` has one value per vertex of `mesh` (mm). Writes `png` atomically. Throws
// NothingToRenderError for an empty mesh, InvalidInputError when the sizes differ or a value is not finite
// (NaN), ConfigError for bad options, and what render_meshes_png throws.
DistanceMapResult render_distance_map_png(const TriMesh& mesh, const std::vector<double>& distance_mm,
                                          const DistanceMapOptions& options, const std::filesystem::path& png);

}  // namespace ivorybill::qa
