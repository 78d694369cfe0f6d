// A surface painted per vertex (skinning weights: the dominant bone's colour, or one bone's weight on the
// viridis ramp), with a legend of named colours or a 0..1 colour bar. Camera, framing, lights, orientation
// words and scale bar are those of render_meshes_png (render_scene.h), so it lies beside the plain render.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "core/tri_mesh.h"
#include "qa/mesh_render.h"

namespace ivorybill::qa {

struct VertexColourOptions {
  RenderOptions render;  // size, view, axes, overlays
  std::string title;     // top-left text; empty: render.title, else "<view> view"
  // Named colours listed bottom right (at most 12 are drawn; the rest are counted), or, when empty and
  // colour_bar is not, a viridis bar from 0 to 1 with this caption ("weight of l_elbow").
  std::vector<std::pair<std::string, glm::dvec3>> legend;
  std::string colour_bar;
  // The values the bar's ends stand for (the caller mapped them to viridis 0 and 1): its tick labels.
  double bar_min = 0.0, bar_max = 1.0;
};

// rgb: one 0..1 colour per vertex. Writes `png` atomically. Throws NothingToRenderError for an empty mesh,
// InvalidInputError when the sizes differ or a colour is not finite, and what render_meshes_png throws.
void render_vertex_colours_png(const TriMesh& mesh, const std::vector<glm::dvec3>& rgb,
                               const VertexColourOptions& options, const std::filesystem::path& png);

}  // namespace ivorybill::qa
