#include "qa/joint_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkNew.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTextProperty.h>

#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa/render_scene.h"

namespace ivorybill::qa {

glm::dvec3 categorical_colour(std::size_t i) {
  // Okabe & Ito (2008), "Color Universal Design": orange, sky blue, bluish green, yellow, blue, vermillion,
  // reddish purple; then three muted tones so that neighbouring bones of a chain stay distinct. None is grey:
  // grey is for the pieces no rule named.
  static const glm::dvec3 palette[] = {{0.902, 0.624, 0.000}, {0.337, 0.706, 0.914}, {0.000, 0.620, 0.451},
                                       {0.941, 0.894, 0.259}, {0.000, 0.447, 0.698}, {0.835, 0.369, 0.000},
                                       {0.800, 0.475, 0.655}, {0.400, 0.380, 0.720}, {0.550, 0.340, 0.200},
                                       {0.400, 0.550, 0.300}};
  return palette[i % (sizeof(palette) / sizeof(palette[0]))];
}

TriMesh sphere_mesh(const glm::dvec3& centre, double radius_mm, int rings) {
  rings = std::max(rings, 3);
  const int segments = 2 * rings;
  constexpr double pi = 3.14159265358979323846;
  TriMesh m;
  m.vertices.push_back(centre + glm::dvec3(0, 0, radius_mm));  // north pole
  for (int r = 1; r < rings; ++r) {
    const double th = pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double ph = 2.0 * pi * s / segments;
      m.vertices.push_back(centre +
                           radius_mm * glm::dvec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  }
  m.vertices.push_back(centre - glm::dvec3(0, 0, radius_mm));  // south pole
  const auto ring = [&](int r, int s) { return static_cast<std::int32_t>(1 + (r - 1) * segments + (s % segments)); };
  const auto south = static_cast<std::int32_t>(m.vertices.size() - 1);
  for (int s = 0; s < segments; ++s) m.triangles.push_back({0, ring(1, s), ring(1, s + 1)});
  for (int r = 1; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      m.triangles.push_back({ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)});
      m.triangles.push_back({ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)});
    }
  for (int s = 0; s < segments; ++s) m.triangles.push_back({ring(rings - 1, s), south, ring(rings - 1, s + 1)});
  return m;
}

std::string JointRenderOptions::validate() const {
  if (std::string why = render.validate(); !why.empty()) return why;
  if (!(min_radius_mm > 0 && max_radius_mm >= min_radius_mm && max_radius_mm < 1e3))
    return fmt::format("glyph radii [{}, {}] mm must satisfy 0 < min <= max < 1000", min_radius_mm, max_radius_mm);
  return {};
}

JointRenderResult render_joints_png(const std::vector<MeshLayer>& bones, const std::vector<JointGlyph>& joints,
                                    const JointRenderOptions& o, const std::filesystem::path& png) {
  using namespace detail;
  const auto start = std::chrono::steady_clock::now();
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("joint render options: " + why);
  JointRenderResult result;
  std::vector<const MeshLayer*> drawn;
  std::vector<const TriMesh*> meshes;
  for (const auto& l : bones)
    if (l.mesh && !l.mesh->empty() && !l.mesh->vertices.empty()) drawn.push_back(&l), meshes.push_back(l.mesh);
  if (drawn.empty())
    throw NothingToRenderError(fmt::format("render {}: no bone mesh to draw", png.filename().string()));
  auto glyph_radius = [&](const JointGlyph& j) {
    return std::clamp(std::isfinite(j.sd_mm) ? j.sd_mm : o.max_radius_mm, o.min_radius_mm, o.max_radius_mm);
  };
  // Framed on the bones only: a glyph never widens the picture.
  const Framing framing = frame_meshes(meshes, o.render);
  result.mm_per_px = framing.mm_per_px;

  ensure_display();
  std::lock_guard lock(render_mutex());
  vtkSmartPointer<vtkRenderer> renderer = make_renderer(o.render, framing);
  // Glyphs are drawn in front of every bone (a joint centre lies inside the bone ends, where its sphere
  // would be hidden): the near clipping plane is moved toward the camera to make room for them.
  vtkCamera* camera = renderer->GetActiveCamera();
  double near_far[2];
  camera->GetClippingRange(near_far);
  camera->SetClippingRange(std::max(1e-3, near_far[0] - 2.0 * o.max_radius_mm - 2.0), near_far[1]);
  auto add_mesh = [&](const TriMesh& mesh, const std::string& name, const glm::dvec3& rgb, double specular,
                      double ambient = 0.25) {
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(with_normals(to_polydata(mesh, name)));
    mapper->ScalarVisibilityOff();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    vtkProperty* p = actor->GetProperty();
    p->SetColor(rgb.r, rgb.g, rgb.b);
    p->SetAmbient(ambient);
    p->SetDiffuse(1.0 - ambient);
    p->SetSpecular(specular);
    p->SetSpecularPower(30.0);
    p->SetInterpolationToGouraud();
    renderer->AddActor(actor);
  };
  for (const MeshLayer* l : drawn) add_mesh(*l->mesh, l->name, l->rgb, 0.2), ++result.bones_drawn;
  // Glyphs drawn over the bones: the joint sits inside the bone ends, so its sphere would be hidden.
  // Each sphere is moved along the line of sight to just in front of the bones (inside the widened clipping
  // range): orthographic, so its place and size in the picture do not change.
  for (const auto& j : joints) {
    if (!std::isfinite(j.centre.x + j.centre.y + j.centre.z)) continue;
    const double r = glyph_radius(j);
    const glm::dvec3 d = j.centre - framing.centre;
    const double depth = glm::dot(d, framing.toward_eye);
    add_mesh(sphere_mesh(j.centre + framing.toward_eye * (framing.half.z + r + 0.5 - depth), r, 10), j.label, j.rgb, 0.3,
             0.55);
    ++result.joints_drawn;
    // Label beside the glyph: screen position from the orthographic framing (origin bottom-left).
    const double x = 0.5 * o.render.width + glm::dot(d, framing.right) / framing.mm_per_px;
    const double y = 0.5 * o.render.height + glm::dot(d, framing.up) / framing.mm_per_px;
    renderer->AddActor2D(text_actor(j.label, 12, kInk, static_cast<int>(x) + 8, static_cast<int>(y) + 8, VTK_TEXT_LEFT,
                                    VTK_TEXT_BOTTOM, true));
  }
  std::string title = o.render.title.empty() ? fmt::format("{} view: bones and joint centres", view_name(o.render.view))
                                             : o.render.title;
  renderer->AddActor2D(text_actor(title, 16, kInk, 10, o.render.height - 8, VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  renderer->AddActor2D(text_actor(o.legend.empty() ? "joint spheres: radius = sd (clamped)" : o.legend, 13, kMutedInk, 10,
                                  o.render.height - 30, VTK_TEXT_LEFT, VTK_TEXT_TOP));
  add_orientation_and_scale(renderer, o.render, framing);
  RgbImage image = render_to_image(renderer, o.render, png.filename().string());
  write_png(image, png);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace ivorybill::qa
