#include "surface/vtk_mesh.h"

#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTypeInt32Array.h>

#include "core/error.h"

namespace ivorybill::surface {

static_assert(sizeof(glm::dvec3) == 3 * sizeof(double), "glm::dvec3 must be three packed doubles");

vtkSmartPointer<vtkPolyData> to_vtk_polydata(const TriMesh& mesh) {
  vtkNew<vtkDoubleArray> coordinates;
  coordinates->SetNumberOfComponents(3);
  coordinates->SetNumberOfTuples(static_cast<vtkIdType>(mesh.vertices.size()));
  if (!mesh.vertices.empty())
    std::memcpy(coordinates->GetPointer(0), mesh.vertices.data(), mesh.vertices.size() * sizeof(glm::dvec3));
  vtkNew<vtkPoints> points;
  points->SetData(coordinates);

  // 32-bit offsets and connectivity: the index array is copied as is, and half the memory of vtkIdType.
  const auto n = static_cast<vtkIdType>(mesh.triangles.size());
  vtkNew<vtkTypeInt32Array> offsets;
  offsets->SetNumberOfTuples(n + 1);
  std::int32_t* off = offsets->GetPointer(0);
  for (vtkIdType i = 0; i <= n; ++i) off[i] = static_cast<std::int32_t>(3 * i);
  vtkNew<vtkTypeInt32Array> connectivity;
  connectivity->SetNumberOfTuples(3 * n);
  if (n > 0) std::memcpy(connectivity->GetPointer(0), mesh.triangles.data(), 3 * n * sizeof(std::int32_t));
  vtkNew<vtkCellArray> polys;
  polys->SetData(offsets, connectivity);

  auto polydata = vtkSmartPointer<vtkPolyData>::New();
  polydata->SetPoints(points);
  polydata->SetPolys(polys);
  return polydata;
}

TriMesh from_vtk_polydata(vtkPolyData* polydata) {
  TriMesh mesh;
  if (!polydata || !polydata->GetPoints()) return mesh;
  const vtkIdType np = polydata->GetNumberOfPoints();
  if (np > std::numeric_limits<std::int32_t>::max())
    throw InvalidInputError(fmt::format("mesh has {} vertices; at most 2^31 - 1 are supported", np));
  mesh.vertices.resize(static_cast<std::size_t>(np));
  vtkDataArray* data = polydata->GetPoints()->GetData();
  if (auto* d = vtkDoubleArray::SafeDownCast(data); d && d->GetNumberOfComponents() == 3) {
    if (np > 0) std::memcpy(mesh.vertices.data(), d->GetPointer(0), np * sizeof(glm::dvec3));
  } else if (auto* f = vtkFloatArray::SafeDownCast(data); f && f->GetNumberOfComponents() == 3) {
    // Contour filters emit float points; a typed loop, not GetTuple's virtual call per point.
    const float* p = f->GetPointer(0);
    for (vtkIdType i = 0; i < np; ++i) mesh.vertices[i] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
  } else if (np > 0) {
    for (vtkIdType i = 0; i < np; ++i) {
      double p[3];
      data->GetTuple(i, p);
      mesh.vertices[i] = {p[0], p[1], p[2]};
    }
  }
  vtkCellArray* polys = polydata->GetPolys();
  if (!polys) return mesh;
  mesh.triangles.reserve(static_cast<std::size_t>(polys->GetNumberOfCells()));
  auto check = [&](vtkIdType id) {
    if (id < 0 || id >= np)
      throw InvalidInputError(fmt::format("mesh polygon refers to vertex {} of {}", id, np));
    return static_cast<std::int32_t>(id);
  };
  auto it = vtk::TakeSmartPointer(polys->NewIterator());
  for (it->GoToFirstCell(); !it->IsDoneWithTraversal(); it->GoToNextCell()) {
    vtkIdType size;
    const vtkIdType* ids;
    it->GetCurrentCell(size, ids);
    for (vtkIdType k = 1; k + 1 < size; ++k) mesh.triangles.push_back({check(ids[0]), check(ids[k]), check(ids[k + 1])});
  }
  return mesh;
}

}  // namespace ivorybill::surface
