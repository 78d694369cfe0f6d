#include "qa/vertex_colour_render.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "qa/chart.h"
#include "qa/distance_map.h"
#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa/render_scene.h"

namespace ivorybill::qa {
namespace {

constexpr std::size_t kMaxLegendRows = 12;

void add_legend(vtkRenderer* renderer, const RenderOptions& o,
                const std::vector<std::pair<std::string, glm::dvec3>>& legend) {
  using detail::kInk;
  const std::size_t rows = std::min(legend.size(), kMaxLegendRows);
  const double row_px = 16, x1 = o.width - 12, x0 = x1 - 170;
  const double y0 = 30, y1 = y0 + row_px * static_cast<double>(rows + (legend.size() > rows ? 1 : 0)) + 6;
  renderer->AddActor2D(detail::rect_actor(x0 - 6, y0 - 6, x1 + 4, y1, o.background));
  for (std::size_t k = 0; k < rows; ++k) {
    const double y = y1 - 6 - row_px * static_cast<double>(k + 1);
    renderer->AddActor2D(detail::rect_actor(x0, y + 2, x0 + 12, y + 13, legend[k].second));
    renderer->AddActor2D(detail::text_actor(legend[k].first, 12, kInk, static_cast<int>(x0 + 18),
                                            static_cast<int>(y + 8), VTK_TEXT_LEFT, VTK_TEXT_CENTERED));
  }
  if (legend.size() > rows)
    renderer->AddActor2D(detail::text_actor(fmt::format("... and {} more", legend.size() - rows), 12, detail::kMutedInk,
                                            static_cast<int>(x0), static_cast<int>(y0 + 6), VTK_TEXT_LEFT,
                                            VTK_TEXT_CENTERED));
}

void add_unit_bar(vtkRenderer* renderer, const RenderOptions& o, const std::string& caption, double lo, double hi) {
  using detail::kInk;
  const double width = std::min(260.0, 0.35 * o.width), height = 12;
  const double x1 = o.width - 20, x0 = x1 - width, y0 = 36, y1 = y0 + height;
  renderer->AddActor2D(detail::rect_actor(x0 - 8, y0 - 21, x1 + 6, y1 + 20, o.background));
  constexpr int kStrips = 64;
  renderer->AddActor2D(detail::colour_strips_actor(
      x0, y0, x1, y1, kStrips, [](int i) { return viridis(static_cast<double>(i) / (kStrips - 1)); }));
  for (int k = 0; k < 3; ++k) {
    const double x = x0 + width * k / 2.0;
    renderer->AddActor2D(detail::rect_actor(x - 0.5, y0 - 4, x + 0.5, y0, kInk));
    const int hjust = k == 0 ? VTK_TEXT_LEFT : k == 1 ? VTK_TEXT_CENTERED : VTK_TEXT_RIGHT;
    renderer->AddActor2D(detail::text_actor(tick_text(lo + (hi - lo) * k / 2.0, (hi - lo) / 20.0), 12, kInk,
                                            static_cast<int>(k == 0   ? x0
                                                             : k == 1 ? x
                                                                      : x1),
                                            static_cast<int>(y0 - 5), hjust, VTK_TEXT_TOP));
  }
  renderer->AddActor2D(detail::text_actor(caption, 12, kInk, static_cast<int>((x0 + x1) / 2), static_cast<int>(y1 + 4),
                                          VTK_TEXT_CENTERED, VTK_TEXT_BOTTOM));
}

}  // namespace

void render_vertex_colours_png(const TriMesh& mesh, const std::vector<glm::dvec3>& rgb,
                               const VertexColourOptions& options, const std::filesystem::path& png) {
  using namespace detail;
  const RenderOptions& o = options.render;
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("vertex colour render options: " + why);
  if (mesh.empty() || mesh.vertices.empty())
    throw NothingToRenderError(fmt::format("{}: the mesh is empty", png.filename().string()));
  if (rgb.size() != mesh.vertices.size())
    throw InvalidInputError(fmt::format("{}: {} colours for {} vertices (one per vertex expected)",
                                        png.filename().string(), rgb.size(), mesh.vertices.size()));
  const Framing framing = frame_meshes({&mesh}, o);
  vtkSmartPointer<vtkPolyData> poly = to_polydata(mesh, png.filename().string());
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetName("colour");
  colours->SetNumberOfComponents(3);
  colours->SetNumberOfTuples(static_cast<vtkIdType>(rgb.size()));
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    const glm::dvec3 c = rgb[i];
    if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z))
      throw InvalidInputError(fmt::format("{}: colour of vertex {} is not finite", png.filename().string(), i));
    for (int k = 0; k < 3; ++k)
      colours->SetComponent(static_cast<vtkIdType>(i), k, std::clamp(std::lround(255.0 * c[k]), 0L, 255L));
  }
  poly->GetPointData()->SetScalars(colours);

  ensure_display();
  std::lock_guard lock(render_mutex());
  vtkSmartPointer<vtkRenderer> renderer = make_renderer(o, framing);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(with_normals(poly));
  mapper->SetColorModeToDirectScalars();
  mapper->SetScalarModeToUsePointData();
  mapper->ScalarVisibilityOn();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  vtkProperty* p = actor->GetProperty();
  p->SetAmbient(0.40);  // as the distance map: the colour is the message, the shading gives the shape
  p->SetDiffuse(0.70);
  p->SetSpecular(0.0);
  p->SetInterpolationToGouraud();
  renderer->AddActor(actor);
  const std::string title = !options.title.empty() ? options.title
                            : !o.title.empty()     ? o.title
                                                   : fmt::format("{} view", view_name(o.view));
  renderer->AddActor2D(text_actor(title, 16, kInk, 10, o.height - 8, VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  add_orientation_and_scale(renderer, o, framing);
  if (!options.legend.empty())
    add_legend(renderer, o, options.legend);
  else if (!options.colour_bar.empty())
    add_unit_bar(renderer, o, options.colour_bar, options.bar_min, options.bar_max);
  write_png(render_to_image(renderer, o, png.filename().string()), png);
}

}  // namespace ivorybill::qa
