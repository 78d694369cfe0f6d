// Internal to src/qa: the scene pieces every offscreen surface render shares (mesh_render.cpp,
// distance_map.cpp), so that pictures of the same mesh from two renderers have the same camera, framing,
// lights, orientation words and scale bar and can be laid side by side or differenced.
#pragma once

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <vtkActor2D.h>
#include <vtkPolyData.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <glm/glm.hpp>

#include "core/tri_mesh.h"
#include "qa/mesh_render.h"
#include "qa/png_image.h"

namespace ivorybill::qa::detail {

// One render at a time per process: VTK's X/OpenGL windows are not meant to be driven from several
// threads at once, and the pipeline may call from TBB workers.
std::mutex& render_mutex();

// Camera placement for a view: orthographic, tight on the given meshes' vertices (mm LPS).
struct Framing {
  glm::dvec3 toward_eye, up, right;  // unit; right = screen right
  glm::dvec3 centre;                 // mm LPS, the focal point
  glm::dvec3 half;                   // half extents along right, up, toward_eye, mm
  double parallel_scale = 1;         // mm, half the picture height
  double mm_per_px = 1;
};
Framing frame_meshes(const std::vector<const TriMesh*>& meshes, const RenderOptions& options);

// TriMesh -> vtkPolyData; throws InvalidInputError for non-finite vertices or bad indices.
vtkSmartPointer<vtkPolyData> to_polydata(const TriMesh& mesh, const std::string& name);
// Point normals, split at creases over 60 degrees; point data (scalars) is carried along.
vtkSmartPointer<vtkPolyData> with_normals(vtkPolyData* poly);

// A renderer with the options' background, depth peeling, the fixed camera lights and the camera set.
vtkSmartPointer<vtkRenderer> make_renderer(const RenderOptions& options, const Framing& framing);

vtkSmartPointer<vtkTextActor> text_actor(const std::string& text, int font_px, glm::dvec3 rgb, int x, int y, int hjust,
                                         int vjust, bool bold = false);
// A filled rectangle in display pixels (origin bottom-left, as VTK's 2D overlay counts).
vtkSmartPointer<vtkActor2D> rect_actor(double x0, double y0, double x1, double y1, glm::dvec3 rgb);
// A colour bar's ramp: `strips` flat strips side by side from x0 to x1, strip i coloured colour(i) (RGB in 0...1).
vtkSmartPointer<vtkActor2D> colour_strips_actor(double x0, double y0, double x1, double y1, int strips,
                                                const std::function<glm::dvec3(int)>& colour);

inline constexpr glm::dvec3 kInk{0.13, 0.13, 0.13}, kMutedInk{0.40, 0.40, 0.40};

// Orientation words at the edges and the scale bar (bottom left), as the options ask.
void add_orientation_and_scale(vtkRenderer* renderer, const RenderOptions& options, const Framing& framing);

// Renders offscreen (caller holds render_mutex()) and reads back the pixels, row 0 = top. `what` names
// the picture in errors. Throws ResourceError when OpenGL fails.
RgbImage render_to_image(vtkRenderer* renderer, const RenderOptions& options, const std::string& what);

}  // namespace ivorybill::qa::detail
