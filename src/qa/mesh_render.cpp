#include "qa/mesh_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkNew.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTextProperty.h>

#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa/render_scene.h"

namespace ivorybill::qa {

std::string_view view_name(View v) {
  switch (v) {
    case View::dorsal:
      return "dorsal";
    case View::ventral:
      return "ventral";
    case View::left_lateral:
      return "left lateral";
    case View::right_lateral:
      return "right lateral";
    case View::anterior:
      return "anterior";
    case View::posterior:
      return "posterior";
  }
  return "unknown";
}

std::string RenderOptions::validate() const {
  if (width < 64 || width > 4096 || height < 64 || height > 4096)
    return fmt::format("size {}x{} px is outside [64, 4096] per side", width, height);
  const std::pair<const char*, glm::dvec3> axes[] = {{"anterior", anterior}, {"left", left}, {"dorsal", dorsal}};
  for (const auto& [name, a] : axes)
    if (!(std::abs(glm::length(a) - 1.0) < 1e-3))
      return fmt::format("axis {} ({}, {}, {}) is not a unit vector", name, a.x, a.y, a.z);
  if (std::abs(glm::dot(anterior, left)) > 1e-3 || std::abs(glm::dot(anterior, dorsal)) > 1e-3 ||
      std::abs(glm::dot(left, dorsal)) > 1e-3)
    return "axes anterior, left and dorsal are not orthogonal";
  if (glm::dot(glm::cross(left, dorsal), anterior) < 0)
    return "axes are mirrored: left x dorsal must equal anterior (check the sign of one axis)";
  if (max_depth_peels < 1 || max_depth_peels > 100)
    return fmt::format("max_depth_peels {} is outside [1, 100]", max_depth_peels);
  if (!(margin >= 0 && margin < 0.4)) return fmt::format("margin {} is outside [0, 0.4)", margin);
  for (double c : {background.r, background.g, background.b})
    if (!(c >= 0 && c <= 1)) return "background colour components must be in [0, 1]";
  return {};
}

MeshRenderResult render_meshes_png(const std::vector<MeshLayer>& layers, const RenderOptions& o,
                                   const std::filesystem::path& png) {
  using namespace detail;
  const auto start = std::chrono::steady_clock::now();
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("render options: " + why);
  MeshRenderResult result;
  std::vector<const MeshLayer*> drawn;
  std::vector<const TriMesh*> meshes;
  for (const auto& l : layers) {
    if (!l.mesh || l.mesh->empty() || l.mesh->vertices.empty())
      result.skipped_layers.push_back(l.name.empty() ? "(unnamed)" : l.name);
    else
      drawn.push_back(&l), meshes.push_back(l.mesh);
  }
  if (drawn.empty())
    throw NothingToRenderError(fmt::format("render {}: nothing to draw, every mesh is empty or missing ({})",
                                           png.filename().string(), fmt::join(result.skipped_layers, ", ")));

  const Framing framing = frame_meshes(meshes, o);
  result.mm_per_px = framing.mm_per_px;

  ensure_display();
  std::lock_guard lock(render_mutex());
  vtkSmartPointer<vtkRenderer> renderer = make_renderer(o, framing);
  for (const MeshLayer* l : drawn) {
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(with_normals(to_polydata(*l->mesh, l->name)));
    mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    vtkProperty* p = actor->GetProperty();
    p->SetColor(l->rgb.r, l->rgb.g, l->rgb.b);
    p->SetOpacity(std::clamp(l->opacity, 0.0, 1.0));
    p->SetAmbient(0.25);
    p->SetDiffuse(0.75);
    p->SetSpecular(l->opacity < 1.0 ? 0.10 : 0.25);
    p->SetSpecularPower(30.0);
    p->SetInterpolationToGouraud();
    renderer->AddActor(actor);
    result.triangles_drawn += l->mesh->triangles.size();
  }

  // 2D overlays: title and legend, orientation words, scale bar, skipped layers.
  std::string title = o.title.empty() ? fmt::format("{} view", view_name(o.view)) : o.title;
  renderer->AddActor2D(text_actor(title, 16, kInk, 10, o.height - 8, VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  int legend_y = o.height - 30;
  for (const MeshLayer* l : drawn) {
    renderer->AddActor2D(rect_actor(12, legend_y - 11, 26, legend_y - 1, l->rgb * 0.85));
    std::string text = l->opacity < 1.0 ? fmt::format("{} (translucent)", l->name) : l->name;
    renderer->AddActor2D(text_actor(text, 13, kInk, 32, legend_y, VTK_TEXT_LEFT, VTK_TEXT_TOP));
    legend_y -= 18;
  }
  for (const auto& s : result.skipped_layers) {
    renderer->AddActor2D(text_actor(fmt::format("{}: empty mesh, not drawn", s), 13, {0.65, 0.1, 0.1}, 32, legend_y,
                                    VTK_TEXT_LEFT, VTK_TEXT_TOP));
    legend_y -= 18;
  }
  add_orientation_and_scale(renderer, o, framing);

  RgbImage image = render_to_image(renderer, o, png.filename().string());
  write_png(image, png);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace ivorybill::qa
