#include "surface/smoothing.h"

#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include "core/error.h"
#include "surface/components.h"
#include "surface/vtk_errors.h"
#include "surface/vtk_mesh.h"

namespace ivorybill::surface {

std::string SmoothingOptions::validate() const {
  if (iterations < 1 || iterations > 1000) return fmt::format("iterations is {}; allowed 1..1000", iterations);
  if (!(passband > 0.0 && passband < 2.0)) return fmt::format("passband is {}; allowed (0, 2)", passband);
  return {};
}

namespace {

// Per component: scale about the vertex centroid by cbrt(V_before / V_after).
void restore_component_volumes(const TriMesh& before, TriMesh& after) {
  const ComponentLabels labels = label_components(before);
  const std::size_t nc = labels.components.size();
  std::vector<double> volume_after(nc, 0.0);
  std::vector<glm::dvec3> centroid(nc, glm::dvec3(0.0));
  std::vector<std::int64_t> count(nc, 0);
  std::vector<std::int32_t> vertex_component(after.vertices.size(), -1);
  for (std::size_t f = 0; f < after.triangles.size(); ++f) {
    const auto& t = after.triangles[f];
    const std::int32_t c = labels.triangle_component[f];
    for (int k = 0; k < 3; ++k) vertex_component[t[k]] = c;
  }
  for (std::size_t v = 0; v < after.vertices.size(); ++v)
    if (const std::int32_t c = vertex_component[v]; c >= 0) {
      centroid[c] += after.vertices[v];
      ++count[c];
    }
  for (std::size_t c = 0; c < nc; ++c) centroid[c] /= static_cast<double>(std::max<std::int64_t>(count[c], 1));
  // Volume relative to the component's centroid: the same number, fewer cancelling digits.
  for (std::size_t f = 0; f < after.triangles.size(); ++f) {
    const auto& t = after.triangles[f];
    const std::int32_t c = labels.triangle_component[f];
    const glm::dvec3 a = after.vertices[t[0]] - centroid[c], b = after.vertices[t[1]] - centroid[c],
                     d = after.vertices[t[2]] - centroid[c];
    volume_after[c] += glm::dot(a, glm::cross(b, d)) / 6.0;
  }
  std::vector<double> scale(nc, 1.0);
  for (std::size_t c = 0; c < nc; ++c) {
    const double v0 = labels.components[c].enclosed_volume_mm3, v1 = volume_after[c];
    // Open patches and sign flips have no meaningful volume to keep. A speck of a few triangles can
    // collapse almost to a point under the filter; scaling it back by the volume ratio would throw its
    // vertices far out, so only ratios a smoothing filter plausibly causes (within 2x) are undone.
    const double ratio = v1 != 0.0 ? v0 / v1 : 0.0;
    if (v0 * v1 > 0.0 && std::abs(v0) > 1e-12 * std::pow(labels.components[c].area_mm2, 1.5) && ratio > 0.5 &&
        ratio < 2.0)
      scale[c] = std::cbrt(ratio);
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, after.vertices.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v != r.end(); ++v)
                        if (const std::int32_t c = vertex_component[v]; c >= 0)
                          after.vertices[v] = centroid[c] + scale[c] * (after.vertices[v] - centroid[c]);
                    });
}

}  // namespace

TriMesh smooth_mesh(const TriMesh& mesh, const SmoothingOptions& options, const ProgressCallback& progress) {
  if (const std::string problem = options.validate(); !problem.empty()) throw ConfigError("smoothing: " + problem);
  if (mesh.empty()) return mesh;
  vtkSmartPointer<vtkPolyData> input = to_vtk_polydata(mesh);
  vtkNew<vtkWindowedSincPolyDataFilter> smoother;
  detail::VtkFilterGuard guard(smoother, "smoothing (windowed sinc)", sub_progress(progress, 0.0, 0.9));
  smoother->SetInputData(input);
  smoother->SetNumberOfIterations(options.iterations);
  smoother->SetPassBand(options.passband);
  // Normalizing to the unit cube makes the pass band independent of the mesh's size and keeps the
  // Chebyshev recursion well conditioned (VTK's documentation recommends it).
  smoother->NormalizeCoordinatesOn();
  // Isosurfaces have no sharp features to keep; feature-edge detection would only leave voxel steps.
  smoother->FeatureEdgeSmoothingOff();
  // Open boundaries (scan crop planes) stay in place; non-manifold vertices are smoothed along with the rest.
  smoother->BoundarySmoothingOff();
  smoother->NonManifoldSmoothingOn();
  smoother->Update();
  guard.check();

  // Connectivity is unchanged by the filter, so only the points are read back.
  vtkPolyData* out = smoother->GetOutput();
  if (!out || out->GetNumberOfPoints() != static_cast<vtkIdType>(mesh.vertices.size()))
    throw SolverError(fmt::format("smoothing: VTK returned {} points for {} vertices",
                                  out ? out->GetNumberOfPoints() : 0, mesh.vertices.size()));
  TriMesh result;
  result.triangles = mesh.triangles;
  result.vertices.resize(mesh.vertices.size());
  vtkDataArray* data = out->GetPoints()->GetData();
  if (auto* d = vtkDoubleArray::SafeDownCast(data)) {
    std::memcpy(result.vertices.data(), d->GetPointer(0), result.vertices.size() * sizeof(glm::dvec3));
  } else {
    for (std::size_t i = 0; i < result.vertices.size(); ++i) {
      double p[3];
      data->GetTuple(static_cast<vtkIdType>(i), p);
      result.vertices[i] = {p[0], p[1], p[2]};
    }
  }
  if (options.preserve_volume) restore_component_volumes(mesh, result);
  report_progress(progress, "smoothing", 1.0);
  return result;
}

}  // namespace ivorybill::surface
