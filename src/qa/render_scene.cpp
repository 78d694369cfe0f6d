#include "qa/render_scene.h"

#include "qa/headless_display.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkLight.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include "qa/scale_bar.h"

namespace ivorybill::qa::detail {
namespace {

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

// Collects VTK's error events, which VTK otherwise only prints, so they become one exception.
struct VtkErrors {
  std::string first;
  static void on_error(vtkObject*, unsigned long, void* self, void* call_data) {
    auto* e = static_cast<VtkErrors*>(self);
    if (e->first.empty()) e->first = call_data ? static_cast<const char*>(call_data) : "unknown VTK error";
  }
};

}  // namespace

std::mutex& render_mutex() {
  static std::mutex m;
  return m;
}

Framing frame_meshes(const std::vector<const TriMesh*>& meshes, const RenderOptions& o) {
  Framing f;
  const ViewFrame v = view_frame(o);
  f.toward_eye = glm::normalize(v.toward_eye), f.up = glm::normalize(v.up);
  f.right = glm::cross(-f.toward_eye, f.up);  // VTK: screen right = direction of projection x view up
  // Tight framing: the extent of all drawn vertices along the screen axes and the view direction.
  glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const TriMesh* m : meshes)
    for (const auto& p : m->vertices) {
      glm::dvec3 s{glm::dot(p, f.right), glm::dot(p, f.up), glm::dot(p, f.toward_eye)};
      lo = glm::min(lo, s), hi = glm::max(hi, s);
    }
  const glm::dvec3 mid = (lo + hi) * 0.5;
  f.half = glm::max((hi - lo) * 0.5, glm::dvec3(1e-3));
  f.centre = f.right * mid.x + f.up * mid.y + f.toward_eye * mid.z;
  const double aspect = static_cast<double>(o.width) / o.height;
  f.parallel_scale = std::max(f.half.y, f.half.x / aspect) / (1.0 - 2.0 * o.margin);
  f.mm_per_px = 2.0 * f.parallel_scale / o.height;
  return f;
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

vtkSmartPointer<vtkPolyData> with_normals(vtkPolyData* poly) {
  vtkNew<vtkPolyDataNormals> normals;
  normals->SetInputData(poly);
  normals->ComputePointNormalsOn();
  normals->ComputeCellNormalsOff();
  normals->ConsistencyOff();  // triangles are CCW from outside already (tri_mesh.h)
  normals->AutoOrientNormalsOff();
  normals->SplittingOn();
  normals->SetFeatureAngle(60.0);  // keeps real creases (box edges) sharp, smooths CT staircase noise
  normals->Update();
  return normals->GetOutput();
}

vtkSmartPointer<vtkRenderer> make_renderer(const RenderOptions& o, const Framing& f) {
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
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

  vtkCamera* camera = renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  camera->SetFocalPoint(f.centre.x, f.centre.y, f.centre.z);
  const double distance = 4.0 * std::max({f.half.x, f.half.y, f.half.z}) + 10.0;
  const glm::dvec3 eye = f.centre + f.toward_eye * distance;
  camera->SetPosition(eye.x, eye.y, eye.z);
  camera->SetViewUp(f.up.x, f.up.y, f.up.z);
  camera->SetParallelScale(f.parallel_scale);
  camera->SetClippingRange(distance - f.half.z - 1.0, distance + f.half.z + 1.0);
  return renderer;
}

vtkSmartPointer<vtkTextActor> text_actor(const std::string& text, int font_px, glm::dvec3 rgb, int x, int y, int hjust,
                                         int vjust, bool bold) {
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

vtkSmartPointer<vtkActor2D> colour_strips_actor(double x0, double y0, double x1, double y1, int strips,
                                                const std::function<glm::dvec3(int)>& colour) {
  vtkNew<vtkPoints> pts;
  vtkNew<vtkCellArray> quads;
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  for (int i = 0; i < strips; ++i) {
    const double a = x0 + (x1 - x0) * i / strips, b = x0 + (x1 - x0) * (i + 1) / strips;
    const vtkIdType base = pts->GetNumberOfPoints();
    pts->InsertNextPoint(a, y0, 0);
    pts->InsertNextPoint(b, y0, 0);
    pts->InsertNextPoint(b, y1, 0);
    pts->InsertNextPoint(a, y1, 0);
    vtkIdType ids[4] = {base, base + 1, base + 2, base + 3};
    quads->InsertNextCell(4, ids);
    const Rgb8 c = to_rgb8(colour(i));
    const unsigned char rgb[3] = {c.r, c.g, c.b};
    colours->InsertNextTypedTuple(rgb);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(pts);
  poly->SetPolys(quads);
  poly->GetCellData()->SetScalars(colours);
  vtkNew<vtkPolyDataMapper2D> mapper;
  mapper->SetInputData(poly);
  mapper->SetScalarModeToUseCellData();
  mapper->SetColorModeToDirectScalars();
  mapper->ScalarVisibilityOn();
  auto bar = vtkSmartPointer<vtkActor2D>::New();
  bar->SetMapper(mapper);
  return bar;
}

void add_orientation_and_scale(vtkRenderer* renderer, const RenderOptions& o, const Framing& f) {
  if (o.orientation_labels) {
    renderer->AddActor2D(
        text_actor(direction_name(f.up, o), 13, kMutedInk, o.width / 2, o.height - 8, VTK_TEXT_CENTERED, VTK_TEXT_TOP));
    renderer->AddActor2D(
        text_actor(direction_name(-f.up, o), 13, kMutedInk, o.width / 2, 8, VTK_TEXT_CENTERED, VTK_TEXT_BOTTOM));
    renderer->AddActor2D(
        text_actor(direction_name(-f.right, o), 13, kMutedInk, 8, o.height / 2, VTK_TEXT_LEFT, VTK_TEXT_CENTERED));
    renderer->AddActor2D(text_actor(direction_name(f.right, o), 13, kMutedInk, o.width - 8, o.height / 2,
                                    VTK_TEXT_RIGHT, VTK_TEXT_CENTERED));
  }
  if (o.scale_bar) {
    const ScaleBarLength bar = choose_scale_bar(o.width * f.mm_per_px, 0.2);
    const double bar_px = bar.mm / f.mm_per_px;
    const double x0 = 20, y0 = 28;
    renderer->AddActor2D(rect_actor(x0, y0, x0 + bar_px, y0 + 5, kInk));
    renderer->AddActor2D(text_actor(bar.label, 13, kInk, static_cast<int>(x0 + bar_px / 2), static_cast<int>(y0 + 9),
                                    VTK_TEXT_CENTERED, VTK_TEXT_BOTTOM));
  }
}

namespace {

// One offscreen window for every picture of the process: creating a window means a new OpenGL context,
// whose shaders llvmpipe compiles again — most of a picture's time when each had its own window.
struct SharedWindow {
  vtkSmartPointer<vtkRenderWindow> window;
  ~SharedWindow() {
    if (window) window->Finalize();  // before the private X server goes (it was started earlier, ends later)
  }
};
SharedWindow& shared() {
  static SharedWindow w;
  return w;
}

vtkRenderWindow* shared_window() {
  SharedWindow& s = shared();
  if (!s.window) {
    s.window = vtkSmartPointer<vtkRenderWindow>::New();
    s.window->SetDisplayId(shared_display_connection());
    s.window->SetOffScreenRendering(true);
    s.window->SetMultiSamples(0);       // MSAA is not deterministic across drivers and fights depth peeling
    s.window->SetAlphaBitPlanes(true);  // depth peeling needs destination alpha
  }
  return s.window;
}

// After a failure the window may be in any state: the next picture starts with a new one.
void release_shared_window() {
  SharedWindow& s = shared();
  if (s.window) s.window->Finalize();
  s.window = nullptr;
}

}  // namespace

RgbImage render_to_image(vtkRenderer* renderer, const RenderOptions& o, const std::string& what) {
  VtkErrors errors;
  vtkNew<vtkCallbackCommand> on_error;
  on_error->SetCallback(&VtkErrors::on_error);
  on_error->SetClientData(&errors);

  vtkRenderWindow* window = shared_window();
  window->AddObserver(vtkCommand::ErrorEvent, on_error);
  renderer->AddObserver(vtkCommand::ErrorEvent, on_error);
  // The observers' client data lives on this stack frame, and the renderer is this call's: detach both on
  // every way out.
  struct Detach {
    vtkSmartPointer<vtkRenderWindow> w;
    vtkRenderer* r;
    ~Detach() {
      r->RemoveObservers(vtkCommand::ErrorEvent);
      w->RemoveObservers(vtkCommand::ErrorEvent);
      w->RemoveRenderer(r);
    }
  } detach{window, renderer};
  window->SetSize(o.width, o.height);
  window->AddRenderer(renderer);
  window->Render();
  if (!errors.first.empty()) {
    release_shared_window();
    throw ResourceError(fmt::format("render {}: OpenGL rendering failed: {}", what, errors.first));
  }

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOff();
  grab->Update();
  vtkImageData* pixels = grab->GetOutput();
  int dims[3];
  pixels->GetDimensions(dims);
  if (dims[0] != o.width || dims[1] != o.height || pixels->GetNumberOfScalarComponents() != 3) {
    release_shared_window();
    throw ResourceError(fmt::format("render {}: the window gave {}x{} pixels, {}x{} were asked for", what, dims[0],
                                    dims[1], o.width, o.height));
  }
  RgbImage image(o.width, o.height, {});
  const auto* src = static_cast<const std::uint8_t*>(pixels->GetScalarPointer());
  const std::size_t row = static_cast<std::size_t>(o.width) * 3;
  for (int y = 0; y < o.height; ++y)
    std::memcpy(image.rgb.data() + y * row, src + static_cast<std::size_t>(o.height - 1 - y) * row, row);
  return image;
}

}  // namespace ivorybill::qa::detail
