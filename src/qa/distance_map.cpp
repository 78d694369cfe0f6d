#include "qa/distance_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkColorTransferFunction.h>
#include <vtkDoubleArray.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa/render_scene.h"

namespace ivorybill::qa {
namespace {

constexpr int kTableSize = 256;

// matplotlib's viridis (van der Walt & Smith 2015, CC0) sampled at t = 0, 0.1, ..., 1 from its 256-entry
// table; linear interpolation between these stays within a few levels of the full table.
constexpr glm::dvec3 kViridis[11] = {
    {0.267004, 0.004874, 0.329415}, {0.282623, 0.140926, 0.457517}, {0.253935, 0.265254, 0.529983},
    {0.206756, 0.371758, 0.553117}, {0.163625, 0.471133, 0.558148}, {0.127568, 0.566949, 0.550556},
    {0.134692, 0.658636, 0.517649}, {0.266941, 0.748751, 0.440573}, {0.477504, 0.821444, 0.318195},
    {0.741388, 0.873449, 0.149561}, {0.993248, 0.906157, 0.143936}};

// The map's colour for each of kTableSize bins over the range.
vtkSmartPointer<vtkLookupTable> make_table(bool signed_map, double max_mm) {
  auto lut = vtkSmartPointer<vtkLookupTable>::New();
  lut->SetNumberOfTableValues(kTableSize);
  for (int i = 0; i < kTableSize; ++i) {
    const double t = static_cast<double>(i) / (kTableSize - 1);
    const glm::dvec3 c = signed_map ? cool_warm(t) : viridis(t);
    lut->SetTableValue(i, c.r, c.g, c.b, 1.0);
  }
  lut->SetTableRange(signed_map ? -max_mm : 0.0, max_mm);
  lut->UseBelowRangeColorOff();
  lut->UseAboveRangeColorOff();  // clamp to the end colours
  return lut;
}

// 99th percentile of |v|; falls back to the largest |v|, then to 1 mm when every value is 0.
double default_range(const std::vector<double>& v) {
  std::vector<double> a(v.size());
  std::transform(v.begin(), v.end(), a.begin(), [](double x) { return std::abs(x); });
  const auto k = static_cast<std::ptrdiff_t>(std::floor(0.99 * static_cast<double>(a.size() - 1)));
  std::nth_element(a.begin(), a.begin() + k, a.end());
  double r = a[static_cast<std::size_t>(k)];
  if (!(r > 0)) r = *std::max_element(a.begin(), a.end());
  return r > 0 ? r : 1.0;
}

std::string mm_label(double v) { return fmt::format("{:.3g}", v); }

// The colour bar: kTableSize flat strips bottom right, tick labels under it, caption over it.
void add_colour_bar(vtkRenderer* renderer, const RenderOptions& o, bool signed_map, double max_mm) {
  const double width = std::min(260.0, 0.35 * o.width), height = 12;
  const double x1 = o.width - 20, x0 = x1 - width, y0 = 36, y1 = y0 + height;
  // A backdrop in the background colour keeps the bar and its labels readable where the mesh reaches
  // the corner (small pictures).
  renderer->AddActor2D(detail::rect_actor(x0 - 8, y0 - 21, x1 + 6, y1 + 20, o.background));
  renderer->AddActor2D(detail::colour_strips_actor(x0, y0, x1, y1, kTableSize, [&](int i) {
    const double t = static_cast<double>(i) / (kTableSize - 1);
    return signed_map ? cool_warm(t) : viridis(t);
  }));

  using detail::kInk;
  using detail::text_actor;
  const double ticks[3] = {signed_map ? -max_mm : 0.0, signed_map ? 0.0 : max_mm / 2, max_mm};
  for (int k = 0; k < 3; ++k) {
    const double x = x0 + width * k / 2.0;
    renderer->AddActor2D(detail::rect_actor(x - 0.5, y0 - 4, x + 0.5, y0, kInk));
    std::string text = mm_label(ticks[k]);
    if (signed_map && k == 2) text = "+" + text;
    if (k == 2) text += " mm";
    const int hjust = k == 0 ? VTK_TEXT_LEFT : k == 1 ? VTK_TEXT_CENTERED : VTK_TEXT_RIGHT;
    renderer->AddActor2D(text_actor(text, 12, kInk,
                                    static_cast<int>(k == 0   ? x0
                                                     : k == 1 ? x
                                                              : x1),
                                    static_cast<int>(y0 - 5), hjust, VTK_TEXT_TOP));
  }
  renderer->AddActor2D(text_actor(signed_map ? "signed distance, mm" : "distance, mm", 12, kInk,
                                  static_cast<int>((x0 + x1) / 2), static_cast<int>(y1 + 4), VTK_TEXT_CENTERED,
                                  VTK_TEXT_BOTTOM));
}

}  // namespace

glm::dvec3 viridis(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 10.0;
  const int i = std::min(9, static_cast<int>(t));
  return glm::mix(kViridis[i], kViridis[i + 1], t - i);
}

glm::dvec3 cool_warm(double t) {
  // Moreland, "Diverging Color Maps for Scientific Visualization" (ISVC 2009): blue (59, 76, 192) to red
  // (180, 4, 38) through grey 0.865 in Msh space; VTK's diverging colour space implements that paper.
  static const vtkSmartPointer<vtkColorTransferFunction> map = [] {
    auto f = vtkSmartPointer<vtkColorTransferFunction>::New();
    f->SetColorSpaceToDiverging();
    f->AddRGBPoint(0.0, 0.230, 0.299, 0.754);
    f->AddRGBPoint(1.0, 0.706, 0.016, 0.150);
    return f;
  }();
  double rgb[3];
  map->GetColor(std::clamp(std::isfinite(t) ? t : 0.5, 0.0, 1.0), rgb);
  return {rgb[0], rgb[1], rgb[2]};
}

std::string DistanceMapOptions::validate() const {
  if (std::string why = render.validate(); !why.empty()) return why;
  if (!(max_mm >= 0 && std::isfinite(max_mm)))
    return fmt::format("max_mm {} must be 0 (automatic) or a positive distance in mm", max_mm);
  return {};
}

DistanceMapResult render_distance_map_png(const TriMesh& mesh, const std::vector<double>& distance_mm,
                                          const DistanceMapOptions& options, const std::filesystem::path& png) {
  using namespace detail;
  const auto start = std::chrono::steady_clock::now();
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("distance map options: " + why);
  const RenderOptions& o = options.render;
  if (mesh.empty() || mesh.vertices.empty())
    throw NothingToRenderError(fmt::format("distance map {}: the mesh is empty", png.filename().string()));
  if (distance_mm.size() != mesh.vertices.size())
    throw InvalidInputError(fmt::format("distance map {}: {} distances for {} vertices (one per vertex expected)",
                                        png.filename().string(), distance_mm.size(), mesh.vertices.size()));
  bool signed_map = false;
  for (std::size_t i = 0; i < distance_mm.size(); ++i) {
    if (!std::isfinite(distance_mm[i]))
      throw InvalidInputError(
          fmt::format("distance map {}: distance at vertex {} is {}", png.filename().string(), i, distance_mm[i]));
    signed_map |= distance_mm[i] < 0;
  }
  DistanceMapResult result;
  result.signed_map = signed_map;
  result.max_mm = options.max_mm > 0 ? options.max_mm : default_range(distance_mm);

  const Framing framing = frame_meshes({&mesh}, o);
  vtkSmartPointer<vtkPolyData> poly = to_polydata(mesh, "distance map");
  vtkNew<vtkDoubleArray> values;
  values->SetName("distance_mm");
  values->SetNumberOfValues(static_cast<vtkIdType>(distance_mm.size()));
  for (std::size_t i = 0; i < distance_mm.size(); ++i) values->SetValue(static_cast<vtkIdType>(i), distance_mm[i]);
  poly->GetPointData()->SetScalars(values);

  ensure_display();
  std::lock_guard lock(render_mutex());
  vtkSmartPointer<vtkRenderer> renderer = make_renderer(o, framing);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(with_normals(poly));
  mapper->SetLookupTable(make_table(signed_map, result.max_mm));
  mapper->UseLookupTableScalarRangeOn();
  mapper->SetScalarModeToUsePointData();
  mapper->ScalarVisibilityOn();
  // Interpolate the value across a triangle and look up its colour per pixel (a texture), so a triangle
  // spanning the range shows the map's colours, not a mix of its corners' colours.
  mapper->InterpolateScalarsBeforeMappingOn();
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  vtkProperty* p = actor->GetProperty();
  // More ambient and no highlight than the plain render: the colour is the message, the shading only
  // gives the shape.
  p->SetAmbient(0.40);
  p->SetDiffuse(0.70);
  p->SetSpecular(0.0);
  p->SetInterpolationToGouraud();
  renderer->AddActor(actor);

  std::string title = !options.title.empty() ? options.title
                      : !o.title.empty()     ? o.title
                                             : fmt::format("{} view, distance", view_name(o.view));
  renderer->AddActor2D(text_actor(title, 16, kInk, 10, o.height - 8, VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  add_orientation_and_scale(renderer, o, framing);
  add_colour_bar(renderer, o, signed_map, result.max_mm);

  RgbImage image = render_to_image(renderer, o, png.filename().string());
  write_png(image, png);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace ivorybill::qa
