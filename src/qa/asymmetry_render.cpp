#include "qa/asymmetry_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty2D.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa/render_scene.h"

namespace ivorybill::qa {
namespace {

constexpr int kTableSize = 256;
// The plane's trace: a blue that stands apart from the grey and the yellow-red ramp.
constexpr glm::dvec3 kPlaneColour{0.10, 0.35, 0.85};
// Agreeing parts: a light neutral grey, darker toward the threshold so the surface still shows its shape.
constexpr glm::dvec3 kAgreeLight{0.86, 0.86, 0.86}, kAgreeDark{0.70, 0.70, 0.70};
// The disagreement ramp: yellow -> orange -> dark red (ColorBrewer YlOrRd end points and middle,
// Harrower & Brewer 2003, "ColorBrewer.org", The Cartographic Journal 40(1)).
constexpr glm::dvec3 kRamp[3] = {{1.000, 0.851, 0.463}, {0.992, 0.553, 0.235}, {0.502, 0.000, 0.149}};

// 99th percentile of the values, at least twice the threshold.
double default_range(const std::vector<double>& v, double threshold) {
  std::vector<double> a(v);
  const auto k = static_cast<std::ptrdiff_t>(std::floor(0.99 * static_cast<double>(a.size() - 1)));
  std::nth_element(a.begin(), a.begin() + k, a.end());
  return std::max(a[static_cast<std::size_t>(k)], 2.0 * threshold);
}

vtkSmartPointer<vtkLookupTable> make_table(double threshold, double max_mm) {
  auto lut = vtkSmartPointer<vtkLookupTable>::New();
  lut->SetNumberOfTableValues(kTableSize);
  for (int i = 0; i < kTableSize; ++i) {
    const double d = max_mm * (i + 0.5) / kTableSize;
    const glm::dvec3 c = asymmetry_colour(d, threshold, max_mm);
    lut->SetTableValue(i, c.r, c.g, c.b, 1.0);
  }
  lut->SetTableRange(0.0, max_mm);
  lut->UseBelowRangeColorOff();
  lut->UseAboveRangeColorOff();
  return lut;
}

// Screen position (pixels, origin bottom-left) of a point, from the orthographic framing.
glm::dvec2 to_screen(const glm::dvec3& p, const detail::Framing& f, const RenderOptions& o) {
  const glm::dvec3 d = p - f.centre;
  return {0.5 * o.width + glm::dot(d, f.right) / f.mm_per_px, 0.5 * o.height + glm::dot(d, f.up) / f.mm_per_px};
}

// A 2D polyline overlay (pixels), `width` px wide.
vtkSmartPointer<vtkActor2D> line_actor(const std::vector<std::pair<glm::dvec2, glm::dvec2>>& segments,
                                       const glm::dvec3& rgb, double width) {
  vtkNew<vtkPoints> pts;
  vtkNew<vtkCellArray> lines;
  for (const auto& [a, b] : segments) {
    const vtkIdType i = pts->InsertNextPoint(a.x, a.y, 0.0), j = pts->InsertNextPoint(b.x, b.y, 0.0);
    vtkIdType ids[2] = {i, j};
    lines->InsertNextCell(2, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetLines(lines);
  vtkNew<vtkPolyDataMapper2D> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor2D>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(rgb.r, rgb.g, rgb.b);
  actor->GetProperty()->SetLineWidth(static_cast<float>(width));
  return actor;
}

// The plane's trace where it crosses the focal plane of the view (for the dorsal, ventral, anterior and
// posterior views of a specimen the midsagittal plane is seen edge-on: the trace is the plane), clipped to
// the picture and drawn dashed. False when the plane is parallel to the screen (no trace).
bool add_plane_trace(vtkRenderer* renderer, const Plane& plane, const detail::Framing& f, const RenderOptions& o) {
  // Screen points (u, v) in mm from the centre satisfy a u + b v + c = 0.
  const double a = glm::dot(plane.normal, f.right), b = glm::dot(plane.normal, f.up);
  const double c = glm::dot(plane.normal, f.centre - plane.point);
  const double ab = std::hypot(a, b);
  if (ab < 0.2) return false;  // nearly parallel to the screen: a trace would mislead
  // The line through the foot point along its direction, long enough to cross the picture.
  const glm::dvec2 foot = -c / (ab * ab) * glm::dvec2(a, b), dir = glm::dvec2(-b, a) / ab;
  const double half_diagonal_mm = 0.5 * std::hypot(o.width, o.height) * f.mm_per_px;
  const double dash = 8.0 * f.mm_per_px, gap = 5.0 * f.mm_per_px;
  std::vector<std::pair<glm::dvec2, glm::dvec2>> segments;
  const glm::dvec2 centre_px(0.5 * o.width, 0.5 * o.height);
  for (double t = -half_diagonal_mm; t < half_diagonal_mm; t += dash + gap) {
    const glm::dvec2 p = foot + t * dir, q = foot + (t + dash) * dir;
    const glm::dvec2 pp = centre_px + p / f.mm_per_px, qq = centre_px + q / f.mm_per_px;
    // Inside the picture, below the title lines and above the bottom edge's words.
    auto inside = [&](const glm::dvec2& s) { return s.x >= 0 && s.y >= 22 && s.x <= o.width && s.y <= o.height - 50; };
    if (inside(pp) && inside(qq)) segments.push_back({pp, qq});
  }
  if (segments.empty()) return false;
  renderer->AddActor2D(line_actor(segments, kPlaneColour, 2.0));
  // Its name at the end nearest the top of the picture.
  const glm::dvec2 end = dir.y >= 0 ? segments.back().second : segments.front().first;
  const glm::dvec2 label = glm::clamp(end, glm::dvec2(60.0, 20.0), glm::dvec2(o.width - 60.0, o.height - 70.0));
  renderer->AddActor2D(detail::text_actor("symmetry plane", 12, kPlaneColour, static_cast<int>(label.x) + 6,
                                          static_cast<int>(label.y), VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  return true;
}

// The colour bar, bottom right: grey to the threshold, the ramp beyond, ticks at 0, threshold and max.
void add_colour_bar(vtkRenderer* renderer, const RenderOptions& o, double threshold, double max_mm) {
  const double width = std::min(260.0, 0.35 * o.width), height = 12;
  const double x1 = o.width - 20, x0 = x1 - width, y0 = 36, y1 = y0 + height;
  renderer->AddActor2D(detail::rect_actor(x0 - 8, y0 - 21, x1 + 6, y1 + 20, o.background));
  renderer->AddActor2D(detail::colour_strips_actor(x0, y0, x1, y1, kTableSize, [&](int i) {
    return asymmetry_colour(max_mm * (i + 0.5) / kTableSize, threshold, max_mm);
  }));
  using detail::kInk;
  const double ticks[3] = {0.0, threshold, max_mm};
  for (int k = 0; k < 3; ++k) {
    const double x = x0 + width * ticks[k] / max_mm;
    renderer->AddActor2D(detail::rect_actor(x - 0.5, y0 - 4, x + 0.5, y0, kInk));
    if (k == 1 && (x - x0 < 30.0 || x1 - x < 40.0)) continue;  // the threshold's label would run into an end's
    const std::string text = fmt::format("{:.3g}{}", ticks[k], k == 2 ? " mm" : "");
    const int hjust = k == 0 ? VTK_TEXT_LEFT : k == 1 ? VTK_TEXT_CENTERED : VTK_TEXT_RIGHT;
    renderer->AddActor2D(detail::text_actor(text, 12, kInk,
                                            static_cast<int>(k == 0   ? x0
                                                             : k == 2 ? x1
                                                                      : x),
                                            static_cast<int>(y0 - 5), hjust, VTK_TEXT_TOP));
  }
  renderer->AddActor2D(detail::text_actor("mirror distance, mm", 12, kInk, static_cast<int>((x0 + x1) / 2),
                                          static_cast<int>(y1 + 4), VTK_TEXT_CENTERED, VTK_TEXT_BOTTOM));
}

}  // namespace

glm::dvec3 asymmetry_colour(double distance_mm, double threshold_mm, double max_mm) {
  if (!std::isfinite(distance_mm)) distance_mm = 0.0;
  if (distance_mm <= threshold_mm)
    return glm::mix(kAgreeLight, kAgreeDark, std::clamp(distance_mm / threshold_mm, 0.0, 1.0));
  const double t = std::clamp((distance_mm - threshold_mm) / std::max(max_mm - threshold_mm, 1e-12), 0.0, 1.0);
  return t < 0.5 ? glm::mix(kRamp[0], kRamp[1], 2.0 * t) : glm::mix(kRamp[1], kRamp[2], 2.0 * t - 1.0);
}

std::string AsymmetryRenderOptions::validate() const {
  if (std::string why = render.validate(); !why.empty()) return why;
  if (!(threshold_mm > 0.0) || !std::isfinite(threshold_mm))
    return fmt::format("threshold_mm {} must be a positive distance in mm", threshold_mm);
  if (!(max_mm >= 0.0) || !std::isfinite(max_mm)) return fmt::format("max_mm {} must be 0 (automatic) or > 0", max_mm);
  if (max_mm > 0.0 && max_mm <= threshold_mm)
    return fmt::format("max_mm {} must exceed threshold_mm {}", max_mm, threshold_mm);
  return {};
}

AsymmetryRenderResult render_asymmetry_png(const TriMesh& mesh, const std::vector<double>& distance_mm,
                                           const Plane& plane, const std::vector<AsymmetryMark>& marks,
                                           const AsymmetryRenderOptions& options, const std::filesystem::path& png) {
  using namespace detail;
  const auto start = std::chrono::steady_clock::now();
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("asymmetry picture options: " + why);
  const RenderOptions& o = options.render;
  if (mesh.empty() || mesh.vertices.empty())
    throw NothingToRenderError(fmt::format("asymmetry picture {}: the mesh is empty", png.filename().string()));
  if (distance_mm.size() != mesh.vertices.size())
    throw InvalidInputError(fmt::format("asymmetry picture {}: {} distances for {} vertices (one per vertex expected)",
                                        png.filename().string(), distance_mm.size(), mesh.vertices.size()));
  for (std::size_t i = 0; i < distance_mm.size(); ++i)
    if (!std::isfinite(distance_mm[i]))
      throw InvalidInputError(
          fmt::format("asymmetry picture {}: distance at vertex {} is {}", png.filename().string(), i, distance_mm[i]));
  AsymmetryRenderResult result;
  result.max_mm = options.max_mm > 0.0 ? options.max_mm : default_range(distance_mm, options.threshold_mm);

  const Framing framing = frame_meshes({&mesh}, o);
  result.mm_per_px = framing.mm_per_px;
  vtkSmartPointer<vtkPolyData> poly = to_polydata(mesh, "asymmetry picture");
  vtkNew<vtkDoubleArray> values;
  values->SetName("mirror_distance_mm");
  values->SetNumberOfValues(static_cast<vtkIdType>(distance_mm.size()));
  for (std::size_t i = 0; i < distance_mm.size(); ++i) values->SetValue(static_cast<vtkIdType>(i), distance_mm[i]);
  poly->GetPointData()->SetScalars(values);

  ensure_display();
  std::lock_guard lock(render_mutex());
  vtkSmartPointer<vtkRenderer> renderer = make_renderer(o, framing);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(with_normals(poly));
  mapper->SetLookupTable(make_table(options.threshold_mm, result.max_mm));
  mapper->UseLookupTableScalarRangeOn();
  mapper->SetScalarModeToUsePointData();
  mapper->ScalarVisibilityOn();
  mapper->InterpolateScalarsBeforeMappingOn();  // the threshold's edge falls inside triangles, not at corners
  vtkNew<vtkActor> actor;
  actor->SetMapper(mapper);
  vtkProperty* p = actor->GetProperty();
  p->SetAmbient(0.40);
  p->SetDiffuse(0.70);
  p->SetSpecular(0.0);
  p->SetInterpolationToGouraud();
  renderer->AddActor(actor);

  result.plane_drawn = add_plane_trace(renderer, plane, framing, o);
  // Region numbers at their centroids, then the legend under the title.
  for (std::size_t k = 0; k < marks.size(); ++k) {
    const glm::dvec2 s = to_screen(marks[k].centroid_mm, framing, o);
    const std::string number = std::to_string(k + 1);
    renderer->AddActor2D(rect_actor(s.x - 8, s.y - 8, s.x + 8, s.y + 8, kInk));
    renderer->AddActor2D(text_actor(number, 12, {1.0, 1.0, 1.0}, static_cast<int>(s.x), static_cast<int>(s.y),
                                    VTK_TEXT_CENTERED, VTK_TEXT_CENTERED, true));
  }
  const std::string title = o.title.empty() ? fmt::format("{} view: asymmetry", view_name(o.view)) : o.title;
  renderer->AddActor2D(text_actor(title, 16, kInk, 10, o.height - 8, VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  int y = o.height - 30;
  if (!options.legend.empty()) {
    renderer->AddActor2D(text_actor(options.legend, 13, kMutedInk, 10, y, VTK_TEXT_LEFT, VTK_TEXT_TOP));
    y -= 18;
  }
  for (std::size_t k = 0; k < marks.size(); ++k, y -= 16)
    renderer->AddActor2D(
        text_actor(fmt::format("{}: {}", k + 1, marks[k].legend), 12, kInk, 10, y, VTK_TEXT_LEFT, VTK_TEXT_TOP));
  add_orientation_and_scale(renderer, o, framing);
  add_colour_bar(renderer, o, options.threshold_mm, result.max_mm);

  RgbImage image = render_to_image(renderer, o, png.filename().string());
  write_png(image, png);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace ivorybill::qa
