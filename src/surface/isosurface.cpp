#include "surface/isosurface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkShortArray.h>

#include "core/error.h"
#include "surface/isosurface_openvdb.h"
#include "surface/vtk_errors.h"
#include "surface/vtk_mesh.h"

namespace ivorybill::surface {
namespace {

std::pair<int, int> field_range(const Volume& field) {
  using Range = std::pair<int, int>;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, field.voxels.size(), 1 << 20),
      Range{std::numeric_limits<int>::max(), std::numeric_limits<int>::min()},
      [&](const tbb::blocked_range<std::size_t>& r, Range acc) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          acc.first = std::min<int>(acc.first, field.voxels[i]);
          acc.second = std::max<int>(acc.second, field.voxels[i]);
        }
        return acc;
      },
      [](Range a, Range b) { return Range{std::min(a.first, b.first), std::max(a.second, b.second)}; });
}

// Flying edges in voxel index space (spacing 1, origin 0): VTK 9.1's vtkImageData direction matrix is
// ignored by the contour filters, so the full geometry is applied afterwards in one pass.
// The int16 voxels are wrapped, not copied (a thesis-size scan is 1 GB).
TriMesh flying_edges_index_space(const Volume& field, double isovalue, const ProgressCallback& progress) {
  const auto& g = field.geometry;
  vtkNew<vtkShortArray> scalars;
  // save = 1: VTK must not free our memory. VTK wants a non-const pointer but only reads.
  scalars->SetArray(const_cast<std::int16_t*>(field.voxels.data()), static_cast<vtkIdType>(field.voxels.size()), 1);
  scalars->SetName("hu");
  vtkNew<vtkImageData> image;
  image->SetDimensions(static_cast<int>(g.dims[0]), static_cast<int>(g.dims[1]), static_cast<int>(g.dims[2]));
  image->SetSpacing(1, 1, 1);
  image->SetOrigin(0, 0, 0);
  image->GetPointData()->SetScalars(scalars);

  vtkNew<vtkFlyingEdges3D> contour;
  detail::VtkFilterGuard guard(contour, "isosurface (flying edges)", progress);
  contour->SetInputData(image);
  contour->SetValue(0, isovalue);
  contour->ComputeNormalsOff();
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->InterpolateAttributesOff();
  contour->Update();
  guard.check();
  vtkPolyData* out = contour->GetOutput();
  if (!out->GetPoints() || out->GetNumberOfPolys() == 0) return {};
  return from_vtk_polydata(out);
}

}  // namespace

IsosurfaceMethod parse_isosurface_method(const std::string& name) {
  if (name == "flying_edges") return IsosurfaceMethod::flying_edges;
  if (name == "openvdb") return IsosurfaceMethod::openvdb;
  throw ConfigError(fmt::format("unknown isosurface method \"{}\"; allowed: flying_edges, openvdb", name));
}

std::string to_string(IsosurfaceMethod method) {
  return method == IsosurfaceMethod::openvdb ? "openvdb" : "flying_edges";
}

std::string IsosurfaceOptions::validate() const {
  if (!std::isfinite(isovalue_hu)) return "isovalue_hu must be a finite number of HU";
  if (!(openvdb_adaptivity >= 0.0 && openvdb_adaptivity <= 1.0))
    return fmt::format("openvdb_adaptivity is {}; allowed 0..1", openvdb_adaptivity);
  if (method == IsosurfaceMethod::flying_edges && openvdb_adaptivity != 0.0)
    return "openvdb_adaptivity applies to method openvdb only; flying_edges has no adaptivity";
  return {};
}

TriMesh extract_isosurface(const Volume& field, const IsosurfaceOptions& options, const ProgressCallback& progress) {
  if (const std::string problem = options.validate(); !problem.empty()) throw ConfigError("isosurface: " + problem);
  const auto& g = field.geometry;
  if (g.voxel_count() <= 0 || field.voxels.size() != static_cast<std::size_t>(g.voxel_count()))
    throw InvalidInputError(fmt::format("isosurface: volume of {}×{}×{} voxels holds {} values", g.dims[0],
                                        g.dims[1], g.dims[2], field.voxels.size()));
  if (g.dims[0] < 2 || g.dims[1] < 2 || g.dims[2] < 2)
    throw InvalidInputError(fmt::format("isosurface: volume of {}×{}×{} voxels is too thin for a surface "
                                        "(needs at least 2 along each axis)",
                                        g.dims[0], g.dims[1], g.dims[2]));
  if (std::max({g.dims[0], g.dims[1], g.dims[2]}) > std::numeric_limits<int>::max())
    throw InvalidInputError("isosurface: volume dimensions exceed VTK's int range");

  TriMesh mesh = options.method == IsosurfaceMethod::openvdb
                     ? detail::openvdb_isosurface_index_space(field, options.isovalue_hu, options.openvdb_adaptivity,
                                                             sub_progress(progress, 0.0, 0.9))
                     : flying_edges_index_space(field, options.isovalue_hu, sub_progress(progress, 0.0, 0.9));
  if (mesh.empty()) {
    const auto [lo, hi] = field_range(field);
    throw InvalidInputError(fmt::format("isovalue {} HU selects no surface; field range is {}…{} HU",
                                        options.isovalue_hu, lo, hi));
  }

  // Index space -> mm LPS. A reflecting geometry (det < 0, e.g. a left-handed direction matrix) would
  // turn outward triangles inward, so their winding is flipped to stay CCW from outside.
  const glm::dmat3 m = g.direction * glm::dmat3(glm::dvec3(g.spacing.x, 0, 0), glm::dvec3(0, g.spacing.y, 0),
                                                glm::dvec3(0, 0, g.spacing.z));
  const glm::dvec3 origin = g.origin;
  const bool flip = glm::determinant(m) < 0.0;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.vertices.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) mesh.vertices[i] = origin + m * mesh.vertices[i];
                    });
  if (flip)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  report_progress(progress, "isosurface", 1.0);
  return mesh;
}

}  // namespace ivorybill::surface
