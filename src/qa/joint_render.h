// The rig QA picture: separated bones, each in its own colour of a categorical palette, with the joint
// centres as spheres whose radius is the centre's standard deviation (clamped to a readable range) and
// their names beside them. Same camera, lights, framing and scale bar as the other surface renders
// (render_scene.h), orthographic, so the glyph sizes are true millimetres.
// Needs an X display (ensure_display() is called here); see headless_display.h.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/tri_mesh.h"
#include "qa/mesh_render.h"

namespace ivorybill::qa {

// Colour i of a 10-colour categorical palette (Okabe & Ito 2008 colour-blind-safe set, extended by three
// muted tones), cycling; 0..1 RGB.
glm::dvec3 categorical_colour(std::size_t i);

// A closed sphere (latitude-longitude, `rings` >= 3), mm; triangles CCW seen from outside.
TriMesh sphere_mesh(const glm::dvec3& centre, double radius_mm, int rings = 12);

struct JointGlyph {
  std::string label;          // drawn beside the glyph
  glm::dvec3 centre{0.0};     // mm LPS
  double sd_mm = 1.0;         // glyph radius before clamping
  glm::dvec3 rgb{0.8, 0.1, 0.1};
};

struct JointRenderOptions {
  RenderOptions render{};          // view (dorsal by default), size, specimen axes, title
  double min_radius_mm = 1.5;      // glyph radius = clamp(sd_mm, min, max)
  double max_radius_mm = 6.0;
  std::string legend;              // one line under the title (e.g. "bones coloured per bone: 41 named")
  std::string validate() const;    // "" or what is wrong
};

struct JointRenderResult {
  int bones_drawn = 0;
  int joints_drawn = 0;
  double mm_per_px = 0.0;
  double seconds = 0.0;
};

// Renders the bone layers (opaque, each with its rgb) and the joint glyphs into `png` (atomic write).
// Throws NothingToRenderError when no bone mesh is non-empty, ConfigError for bad options,
// DisplayUnavailableError without a display, ResourceError when OpenGL fails, IOError on writing.
JointRenderResult render_joints_png(const std::vector<MeshLayer>& bones, const std::vector<JointGlyph>& joints,
                                    const JointRenderOptions& options, const std::filesystem::path& png);

}  // namespace ivorybill::qa
