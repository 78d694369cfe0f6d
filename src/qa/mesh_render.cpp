#include "qa/mesh_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkLight.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa/scale_bar.h"

namespace ivorybill::qa {
namespace {

// One render at a time per process: VTK's X/OpenGL windows are not meant to be driven from several
// threads at once, and the pipeline may call from TBB workers.
std::mutex& render_mutex() {
  static std::mutex m;
  return m;
}

struct ViewFrame {
  glm::dvec3 toward_eye;  // from the specimen to the camera
  glm::dvec3 up;          // screen up
};

ViewFrame view_frame(const RenderOptions& o) {
  switch (o.view) {
    case View::dorsal:
      return {o.dorsal, o.anterior};
    case View::ventral:
      return {-o.dorsal, o.anterior};
    case View::left_lateral:
      return {o.left, o.dorsal};
    case View::right_lateral:
      return {-o.left, o.dorsal};
    case View::anterior:
      return {o.anterior, o.dorsal};
    case View::posterior:
      return {-o.anterior, o.dorsal};
  }
  return {o.dorsal, o.anterior};
}

// The anatomical name of the direction closest to a screen direction.
std::string direction_name(const glm::dvec3& v, const RenderOptions& o) {
  struct Named {
    glm::dvec3 axis;
    const char* plus;
    const char* minus;
  };
  const Named names[] = {
      {o.anterior, "anterior", "posterior"}, {o.left, "left", "right"}, {o.dorsal, "dorsal", "ventral"}};
  const Named* best = &names[0];
  double best_dot = 0;
  for (const auto& n : names)
    if (std::abs(glm::dot(v, n.axis)) > std::abs(best_dot)) best = &n, best_dot = glm::dot(v, n.axis);
  return best_dot >= 0 ? best->plus : best->minus;
}

vtkSmartPointer<vtkPolyData> to_polydata(const TriMesh& mesh, const std::string& name) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(static_cast<vtkIdType>(mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const glm::dvec3& p = mesh.vertices[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw InvalidInputError(fmt::format("render: mesh '{}' vertex {} is not finite", name, i));
    points->SetPoint(static_cast<vtkIdType>(i), p.x, p.y, p.z);
  }
  vtkNew<vtkCellArray> cells;
  cells->AllocateExact(static_cast<vtkIdType>(mesh.triangles.size()),
                       static_cast<vtkIdType>(mesh.triangles.size()) * 3);
  const auto nv = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    vtkIdType ids[3];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] < 0 || tri[k] >= nv)
        throw InvalidInputError(fmt::format("render: mesh '{}' triangle {} uses vertex {} of {}", name, t, tri[k], nv));
      ids[k] = tri[k];
    }
    cells->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(cells);
  return poly;
}

vtkSmartPointer<vtkTextActor> text_actor(const std::string& text, int font_px, glm::dvec3 rgb, int x, int y, int hjust,
                                         int vjust, bool bold = false) {
  auto a = vtkSmartPointer<vtkTextActor>::New();
  a->SetInput(text.c_str());
  vtkTextProperty* p = a->GetTextProperty();
  p->SetFontFamilyToArial();
  p->SetFontSize(font_px);
  p->SetBold(bold);
  p->SetShadow(false);
  p->SetColor(rgb.r, rgb.g, rgb.b);
  p->SetJustification(hjust);
  p->SetVerticalJustification(vjust);
  a->SetDisplayPosition(x, y);
  return a;
}

// A filled rectangle in display pixels (origin bottom-left, as VTK's 2D overlay counts).
vtkSmartPointer<vtkActor2D> rect_actor(double x0, double y0, double x1, double y1, glm::dvec3 rgb) {
  vtkNew<vtkPoints> pts;
  pts->InsertNextPoint(x0, y0, 0);
  pts->InsertNextPoint(x1, y0, 0);
  pts->InsertNextPoint(x1, y1, 0);
  pts->InsertNextPoint(x0, y1, 0);
  vtkNew<vtkCellArray> quad;
  vtkIdType ids[4] = {0, 1, 2, 3};
  quad->InsertNextCell(4, ids);
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetPolys(quad);
  vtkNew<vtkPolyDataMapper2D> mapper;
  mapper->SetInputData(poly);
  auto a = vtkSmartPointer<vtkActor2D>::New();
  a->SetMapper(mapper);
  a->GetProperty()->SetColor(rgb.r, rgb.g, rgb.b);
  return a;
}

// Collects VTK's error events, which VTK otherwise only prints, so they become one exception.
struct VtkErrors {
  std::string first;
  static void on_error(vtkObject*, unsigned long, void* self, void* call_data) {
    auto* e = static_cast<VtkErrors*>(self);
    if (e->first.empty()) e->first = call_data ? static_cast<const char*>(call_data) : "unknown VTK error";
  }
};

}  // namespace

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
  const auto start = std::chrono::steady_clock::now();
  if (std::string why = o.validate(); !why.empty()) throw ConfigError("render options: " + why);
  MeshRenderResult result;
  std::vector<const MeshLayer*> drawn;
  for (const auto& l : layers) {
    if (!l.mesh || l.mesh->empty() || l.mesh->vertices.empty())
      result.skipped_layers.push_back(l.name.empty() ? "(unnamed)" : l.name);
    else
      drawn.push_back(&l);
  }
  if (drawn.empty())
    throw NothingToRenderError(fmt::format("render {}: nothing to draw, every mesh is empty or missing ({})",
                                           png.filename().string(), fmt::join(result.skipped_layers, ", ")));

  const ViewFrame f = view_frame(o);
  const glm::dvec3 toward_eye = glm::normalize(f.toward_eye), up = glm::normalize(f.up);
  const glm::dvec3 right = glm::cross(-toward_eye, up);  // VTK: screen right = direction of projection x view up
  // Tight framing: the extent of all drawn vertices along the screen axes and the view direction.
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const MeshLayer* l : drawn)
    for (const auto& p : l->mesh->vertices) {
      glm::dvec3 s{glm::dot(p, right), glm::dot(p, up), glm::dot(p, toward_eye)};
      lo = glm::min(lo, s), hi = glm::max(hi, s);
    }
  const glm::dvec3 mid = (lo + hi) * 0.5, half = glm::max((hi - lo) * 0.5, glm::dvec3(1e-3));
  const glm::dvec3 centre = right * mid.x + up * mid.y + toward_eye * mid.z;
  const double aspect = static_cast<double>(o.width) / o.height;
  const double parallel_scale = std::max(half.y, half.x / aspect) / (1.0 - 2.0 * o.margin);
  result.mm_per_px = 2.0 * parallel_scale / o.height;

  ensure_display();
  std::lock_guard lock(render_mutex());
  VtkErrors errors;
  vtkNew<vtkCallbackCommand> on_error;
  on_error->SetCallback(&VtkErrors::on_error);
  on_error->SetClientData(&errors);

  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(o.background.r, o.background.g, o.background.b);
  // Order-independent transparency: the skin is correct over the bone whatever the triangle order.
  renderer->SetUseDepthPeeling(true);
  renderer->SetMaximumNumberOfPeels(o.max_depth_peels);
  renderer->SetOcclusionRatio(0.0);  // peel to the end: same picture every time
  renderer->AutomaticLightCreationOff();
  renderer->RemoveAllLights();
  // Fixed camera lights: a key light from the upper left and a weaker fill from the lower right, the
  // same for every view, so shading differences between runs come from the geometry alone.
  vtkNew<vtkLight> key, fill;
  key->SetLightTypeToCameraLight();
  key->SetPosition(-0.5, 0.7, 1.0);
  key->SetFocalPoint(0, 0, 0);
  key->SetIntensity(0.80);
  fill->SetLightTypeToCameraLight();
  fill->SetPosition(0.6, -0.3, 1.0);
  fill->SetFocalPoint(0, 0, 0);
  fill->SetIntensity(0.40);
  renderer->AddLight(key);
  renderer->AddLight(fill);

  for (const MeshLayer* l : drawn) {
    vtkNew<vtkPolyDataNormals> normals;
    normals->SetInputData(to_polydata(*l->mesh, l->name));
    normals->ComputePointNormalsOn();
    normals->ComputeCellNormalsOff();
    normals->ConsistencyOff();  // triangles are CCW from outside already (tri_mesh.h)
    normals->AutoOrientNormalsOff();
    normals->SplittingOn();
    normals->SetFeatureAngle(60.0);  // keeps real creases (box edges) sharp, smooths CT staircase noise
    normals->Update();
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputConnection(normals->GetOutputPort());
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

  vtkCamera* camera = renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  camera->SetFocalPoint(centre.x, centre.y, centre.z);
  const double distance = 4.0 * std::max({half.x, half.y, half.z}) + 10.0;
  const glm::dvec3 eye = centre + toward_eye * distance;
  camera->SetPosition(eye.x, eye.y, eye.z);
  camera->SetViewUp(up.x, up.y, up.z);
  camera->SetParallelScale(parallel_scale);
  camera->SetClippingRange(distance - half.z - 1.0, distance + half.z + 1.0);

  // 2D overlays: title and legend, orientation words, scale bar, skipped layers.
  const glm::dvec3 ink{0.13, 0.13, 0.13}, muted{0.40, 0.40, 0.40};
  std::string title = o.title.empty() ? fmt::format("{} view", view_name(o.view)) : o.title;
  renderer->AddActor2D(text_actor(title, 16, ink, 10, o.height - 8, VTK_TEXT_LEFT, VTK_TEXT_TOP, true));
  int legend_y = o.height - 30;
  for (const MeshLayer* l : drawn) {
    renderer->AddActor2D(rect_actor(12, legend_y - 11, 26, legend_y - 1, l->rgb * 0.85));
    std::string text = l->opacity < 1.0 ? fmt::format("{} (translucent)", l->name) : l->name;
    renderer->AddActor2D(text_actor(text, 13, ink, 32, legend_y, VTK_TEXT_LEFT, VTK_TEXT_TOP));
    legend_y -= 18;
  }
  for (const auto& s : result.skipped_layers) {
    renderer->AddActor2D(text_actor(fmt::format("{}: empty mesh, not drawn", s), 13, {0.65, 0.1, 0.1}, 32, legend_y,
                                    VTK_TEXT_LEFT, VTK_TEXT_TOP));
    legend_y -= 18;
  }
  if (o.orientation_labels) {
    renderer->AddActor2D(
        text_actor(direction_name(up, o), 13, muted, o.width / 2, o.height - 8, VTK_TEXT_CENTERED, VTK_TEXT_TOP));
    renderer->AddActor2D(
        text_actor(direction_name(-up, o), 13, muted, o.width / 2, 8, VTK_TEXT_CENTERED, VTK_TEXT_BOTTOM));
    renderer->AddActor2D(
        text_actor(direction_name(-right, o), 13, muted, 8, o.height / 2, VTK_TEXT_LEFT, VTK_TEXT_CENTERED));
    renderer->AddActor2D(
        text_actor(direction_name(right, o), 13, muted, o.width - 8, o.height / 2, VTK_TEXT_RIGHT, VTK_TEXT_CENTERED));
  }
  if (o.scale_bar) {
    const ScaleBarLength bar = choose_scale_bar(o.width * result.mm_per_px, 0.2);
    const double bar_px = bar.mm / result.mm_per_px;
    const double x0 = 20, y0 = 28;
    renderer->AddActor2D(rect_actor(x0, y0, x0 + bar_px, y0 + 5, ink));
    renderer->AddActor2D(text_actor(bar.label, 13, ink, static_cast<int>(x0 + bar_px / 2), static_cast<int>(y0 + 9),
                                    VTK_TEXT_CENTERED, VTK_TEXT_BOTTOM));
  }

  vtkNew<vtkRenderWindow> window;
  window->AddObserver(vtkCommand::ErrorEvent, on_error);
  renderer->AddObserver(vtkCommand::ErrorEvent, on_error);
  window->SetOffScreenRendering(true);
  window->SetSize(o.width, o.height);
  window->SetMultiSamples(0);       // MSAA is not deterministic across drivers and fights depth peeling
  window->SetAlphaBitPlanes(true);  // depth peeling needs destination alpha
  window->AddRenderer(renderer);
  window->Render();
  if (!errors.first.empty())
    throw ResourceError(fmt::format("render {}: OpenGL rendering failed: {}", png.filename().string(), errors.first));

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOff();
  grab->Update();
  vtkImageData* pixels = grab->GetOutput();
  int dims[3];
  pixels->GetDimensions(dims);
  if (dims[0] != o.width || dims[1] != o.height || pixels->GetNumberOfScalarComponents() != 3)
    throw ResourceError(fmt::format("render {}: the window gave {}x{} pixels, {}x{} were asked for",
                                    png.filename().string(), dims[0], dims[1], o.width, o.height));
  RgbImage image(o.width, o.height, {});
  const auto* src = static_cast<const std::uint8_t*>(pixels->GetScalarPointer());
  const std::size_t row = static_cast<std::size_t>(o.width) * 3;
  for (int y = 0; y < o.height; ++y)
    std::memcpy(image.rgb.data() + y * row, src + static_cast<std::size_t>(o.height - 1 - y) * row, row);
  window->Finalize();  // release the GL context and X window now, not at some later destruction
  write_png(image, png);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace ivorybill::qa
