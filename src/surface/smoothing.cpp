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
  if (!(volume_budget >= 0.0 && volume_budget < 1.0))
    return fmt::format("volume_budget is {}; allowed [0, 1), e.g. 0.005 for 0.5 %", volume_budget);
  if (!(min_budget_fraction >= 0.0 && min_budget_fraction <= 1.0))
    return fmt::format("min_budget_fraction is {}; allowed [0, 1]", min_budget_fraction);
  return {};
}

nlohmann::json SmoothingResult::to_json() const {
  return {{"volume_before_mm3", volume_before_mm3},
          {"volume_after_mm3", volume_after_mm3},
          {"relative_change", relative_change},
          {"max_component_relative_change", max_component_relative_change},
          {"components", components},
          {"corrected_components", corrected_components},
          {"uncorrected_components", uncorrected_components},
          {"restored_components", restored_components},
          {"volume_budget", volume_budget},
          {"within_budget", within_budget}};
}

namespace {

// Which component each vertex belongs to (-1: unreferenced), from the triangles' labels.
std::vector<std::int32_t> vertex_components(const TriMesh& mesh, const ComponentLabels& labels) {
  std::vector<std::int32_t> vc(mesh.vertices.size(), -1);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) vc[mesh.triangles[f][k]] = labels.triangle_component[f];
  return vc;
}

struct ComponentMeasures {
  std::vector<double> volume, area, mean_edge;
};

// Signed volume relative to each component's first vertex (the same number, fewer cancelling digits).
ComponentMeasures measure_components(const TriMesh& mesh, const ComponentLabels& labels) {
  const std::size_t nc = labels.components.size();
  ComponentMeasures m{std::vector<double>(nc, 0.0), std::vector<double>(nc, 0.0), std::vector<double>(nc, 0.0)};
  std::vector<std::int64_t> triangles(nc, 0);
  std::vector<glm::dvec3> ref(nc, glm::dvec3(0.0));
  std::vector<char> has_ref(nc, 0);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const std::int32_t c = labels.triangle_component[f];
    if (!has_ref[c]) ref[c] = mesh.vertices[t[0]], has_ref[c] = 1;
    const glm::dvec3 a = mesh.vertices[t[0]] - ref[c], b = mesh.vertices[t[1]] - ref[c], d = mesh.vertices[t[2]] - ref[c];
    m.volume[c] += glm::dot(a, glm::cross(b, d)) / 6.0;
    m.area[c] += 0.5 * glm::length(glm::cross(b - a, d - a));
    m.mean_edge[c] += glm::length(b - a) + glm::length(d - b) + glm::length(a - d);
    ++triangles[c];
  }
  for (std::size_t c = 0; c < nc; ++c) m.mean_edge[c] /= static_cast<double>(std::max<std::int64_t>(3 * triangles[c], 1));
  return m;
}

// Open patches and sign flips have no meaningful volume to keep. Otherwise the limit depends on how the
// volume is restored. A rescale by cbrt(V0/V1) moves vertices in proportion to the component's size, so
// a speck that collapsed almost to a point would be thrown far out: only ratios within 2x are undone.
// A normal offset moves every vertex by d ~ (V0 - V1) / area, whatever the component's size: it is undone
// while d stays within the component's mean edge length (thin bones the filter shrank to a third of their
// volume need ~0.3 mm on the sample phantom; a collapsed speck would need more and is left).
bool correctable(SmoothingOptions::Correction correction, double v0, double v1, double area0, double area1,
                 double mean_edge) {
  if (!(v0 * v1 > 0.0) || std::abs(v0) <= 1e-12 * std::pow(area0, 1.5)) return false;
  if (correction == SmoothingOptions::Correction::rescale) {
    const double ratio = v0 / v1;
    return ratio > 0.5 && ratio < 2.0;
  }
  return area1 > 0.0 && std::abs(v0 - v1) / area1 <= mean_edge;
}

// Per component: scale about the vertex centroid by cbrt(V_before / V_after).
void rescale_components(const ComponentLabels& labels, const std::vector<std::int32_t>& vertex_component,
                        const std::vector<char>& correct, TriMesh& after) {
  const std::size_t nc = labels.components.size();
  std::vector<glm::dvec3> centroid(nc, glm::dvec3(0.0));
  std::vector<std::int64_t> count(nc, 0);
  for (std::size_t v = 0; v < after.vertices.size(); ++v)
    if (const std::int32_t c = vertex_component[v]; c >= 0) centroid[c] += after.vertices[v], ++count[c];
  for (std::size_t c = 0; c < nc; ++c) centroid[c] /= static_cast<double>(std::max<std::int64_t>(count[c], 1));
  const ComponentMeasures m = measure_components(after, labels);
  std::vector<double> scale(nc, 1.0);
  for (std::size_t c = 0; c < nc; ++c)
    if (correct[c]) scale[c] = std::cbrt(labels.components[c].enclosed_volume_mm3 / m.volume[c]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, after.vertices.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v != r.end(); ++v)
                        if (const std::int32_t c = vertex_component[v]; c >= 0)
                          after.vertices[v] = centroid[c] + scale[c] * (after.vertices[v] - centroid[c]);
                    });
}

// Per component: offset along unit area-weighted vertex normals by d, with dV/dd ~ area; a few Newton
// steps make V(d) = V_before to ~1e-10 relative (V is cubic in d, and d is a fraction of an edge).
void offset_components(const ComponentLabels& labels, const std::vector<std::int32_t>& vertex_component,
                       const std::vector<char>& correct, TriMesh& after) {
  const std::size_t nc = labels.components.size();
  std::vector<glm::dvec3> normal(after.vertices.size(), glm::dvec3(0.0));
  for (const auto& t : after.triangles) {
    const glm::dvec3 n = glm::cross(after.vertices[t[1]] - after.vertices[t[0]], after.vertices[t[2]] - after.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) normal[t[k]] += n;
  }
  for (auto& n : normal) {
    const double l = glm::length(n);
    n = l > 0.0 ? n / l : glm::dvec3(0.0);
  }
  const std::vector<glm::dvec3> base = after.vertices;
  std::vector<double> offset(nc, 0.0);
  for (int step = 0; step < 6; ++step) {
    const ComponentMeasures m = measure_components(after, labels);
    bool converged = true;
    for (std::size_t c = 0; c < nc; ++c) {
      if (!correct[c] || m.area[c] <= 0.0) continue;
      const double v0 = labels.components[c].enclosed_volume_mm3, dv = v0 - m.volume[c];
      if (std::abs(dv) > 1e-11 * std::abs(v0)) converged = false;
      offset[c] += dv / m.area[c];
    }
    if (converged) break;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, after.vertices.size(), 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t v = r.begin(); v != r.end(); ++v)
                          if (const std::int32_t c = vertex_component[v]; c >= 0 && correct[c])
                            after.vertices[v] = base[v] + offset[c] * normal[v];
                      });
  }
}

TriMesh windowed_sinc(const TriMesh& mesh, const SmoothingOptions& options, const ProgressCallback& progress);

}  // namespace

namespace {

TriMesh windowed_sinc(const TriMesh& mesh, const SmoothingOptions& options, const ProgressCallback& progress) {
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
  return result;
}

}  // namespace

SmoothingResult smooth_mesh_measured(const TriMesh& mesh, const SmoothingOptions& options,
                                     const ProgressCallback& progress) {
  if (const std::string problem = options.validate(); !problem.empty()) throw ConfigError("smoothing: " + problem);
  SmoothingResult r;
  r.volume_budget = options.volume_budget;
  if (mesh.empty()) {
    r.mesh = mesh;
    r.within_budget = true;
    return r;
  }
  r.mesh = windowed_sinc(mesh, options, progress);
  const ComponentLabels labels = label_components(mesh);
  const std::size_t nc = labels.components.size();
  r.components = static_cast<std::int64_t>(nc);
  const std::vector<std::int32_t> vertex_component = vertex_components(mesh, labels);
  std::vector<char> correct(nc, 0);
  if (options.preserve_volume) {
    const ComponentMeasures m = measure_components(r.mesh, labels);
    for (std::size_t c = 0; c < nc; ++c) {
      correct[c] = correctable(options.correction, labels.components[c].enclosed_volume_mm3, m.volume[c],
                               labels.components[c].area_mm2, m.area[c], m.mean_edge[c]);
      r.corrected_components += correct[c];
    }
    r.uncorrected_components = r.components - r.corrected_components;
    if (options.correction == SmoothingOptions::Correction::rescale)
      rescale_components(labels, vertex_component, correct, r.mesh);
    else
      offset_components(labels, vertex_component, correct, r.mesh);
  }
  ComponentMeasures m = measure_components(r.mesh, labels);
  if (options.preserve_volume) {
    // A piece still outside the budget after the correction — a thin bone one or two slices long, which
    // the filter flattens — keeps its unsmoothed shape: a staircase is a smaller error than a lost bone.
    std::vector<char> restore(nc, 0);
    for (std::size_t c = 0; c < nc; ++c) {
      const double v0 = labels.components[c].enclosed_volume_mm3;
      restore[c] = v0 != 0.0 && std::abs(m.volume[c] - v0) > options.volume_budget * std::abs(v0);
      r.restored_components += restore[c];
    }
    if (r.restored_components > 0) {
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
        if (vertex_component[v] >= 0 && restore[vertex_component[v]]) r.mesh.vertices[v] = mesh.vertices[v];
      m = measure_components(r.mesh, labels);
    }
  }
  double total_abs = 0.0;
  for (const auto& c : labels.components) r.volume_before_mm3 += c.enclosed_volume_mm3, total_abs += std::abs(c.enclosed_volume_mm3);
  for (double v : m.volume) r.volume_after_mm3 += v;
  r.relative_change = r.volume_before_mm3 != 0.0 ? (r.volume_after_mm3 - r.volume_before_mm3) / std::abs(r.volume_before_mm3) : 0.0;
  for (std::size_t c = 0; c < nc; ++c) {
    const double v0 = labels.components[c].enclosed_volume_mm3;
    if (std::abs(v0) < options.min_budget_fraction * total_abs) continue;
    r.max_component_relative_change = std::max(r.max_component_relative_change, std::abs(m.volume[c] - v0) / std::abs(v0));
  }
  r.within_budget = std::abs(r.relative_change) <= options.volume_budget &&
                    r.max_component_relative_change <= options.volume_budget;
  report_progress(progress, "smoothing", 1.0);
  return r;
}

SmoothingResult smooth_mesh_within_budget(const TriMesh& mesh, const SmoothingOptions& options,
                                          const ProgressCallback& progress) {
  SmoothingResult r = smooth_mesh_measured(mesh, options, progress);
  if (!r.within_budget)
    throw InvalidInputError(fmt::format(
        "smoothing changed the enclosed volume by {:.3f} % (whole mesh {:.1f} -> {:.1f} mm^3; largest change of a "
        "component holding >= {:g} of the volume: {:.3f} %), more than the budget of {:.3f} %; {} of {} components "
        "could not be corrected{}",
        100.0 * r.relative_change, r.volume_before_mm3, r.volume_after_mm3, options.min_budget_fraction,
        100.0 * r.max_component_relative_change, 100.0 * options.volume_budget, r.uncorrected_components, r.components,
        options.preserve_volume ? "" : " (preserve_volume is off)"));
  return r;
}

TriMesh smooth_mesh(const TriMesh& mesh, const SmoothingOptions& options, const ProgressCallback& progress) {
  return smooth_mesh_measured(mesh, options, progress).mesh;
}

}  // namespace ivorybill::surface
