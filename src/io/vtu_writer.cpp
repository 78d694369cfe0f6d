#include "io/vtu_writer.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkTypeInt32Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include "core/error.h"
#include "io/string_checked_xml_reader.h"
#include "io/vtk_xml_io.h"

namespace ivorybill::io {
namespace {

static_assert(sizeof(glm::dvec3) == 3 * sizeof(double), "glm::dvec3 must be three packed doubles");

void check_grid(const std::filesystem::path& path, const TetGrid& g) {
  const auto n = static_cast<std::int64_t>(g.points.size());
  for (std::size_t t = 0; t < g.tets.size(); ++t)
    for (std::int32_t v : g.tets[t])
      if (v < 0 || v >= n)
        throw InvalidInputError(fmt::format("{}: tetrahedron {} names point {} of {}", path.string(), t, v, n));
  for (const VtuIntCellArray& a : g.cell_arrays)
    if (a.values.size() != g.tets.size())
      throw InvalidInputError(fmt::format("{}: cell array '{}' has {} values for {} tetrahedra", path.string(), a.name,
                                          a.values.size(), g.tets.size()));
  for (const VtuCellArray& a : g.cell_value_arrays)
    if (a.components < 1 || a.values.size() != g.tets.size() * static_cast<std::size_t>(a.components))
      throw InvalidInputError(fmt::format("{}: cell array '{}' has {} values of {} components for {} tetrahedra",
                                          path.string(), a.name, a.values.size(), a.components, g.tets.size()));
  for (const VtuPointArray& a : g.point_arrays)
    if (a.components < 1 || a.values.size() != g.points.size() * static_cast<std::size_t>(a.components))
      throw InvalidInputError(fmt::format("{}: point array '{}' has {} values of {} components for {} points",
                                          path.string(), a.name, a.values.size(), a.components, g.points.size()));
}

}  // namespace

void write_vtu(const std::filesystem::path& path, const TetGrid& g) {
  check_grid(path, g);
  vtkNew<vtkDoubleArray> coordinates;
  coordinates->SetNumberOfComponents(3);
  coordinates->SetNumberOfTuples(static_cast<vtkIdType>(g.points.size()));
  if (!g.points.empty()) std::memcpy(coordinates->GetPointer(0), g.points.data(), g.points.size() * sizeof(glm::dvec3));
  vtkNew<vtkPoints> points;
  points->SetData(coordinates);
  const auto n = static_cast<vtkIdType>(g.tets.size());
  vtkNew<vtkTypeInt32Array> offsets, connectivity;
  offsets->SetNumberOfTuples(n + 1);
  for (vtkIdType i = 0; i <= n; ++i) offsets->SetValue(i, static_cast<std::int32_t>(4 * i));
  connectivity->SetNumberOfTuples(4 * n);
  if (n > 0) std::memcpy(connectivity->GetPointer(0), g.tets.data(), 4 * n * sizeof(std::int32_t));
  vtkNew<vtkCellArray> cells;
  cells->SetData(offsets, connectivity);
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(points);
  grid->SetCells(VTK_TETRA, cells);
  for (const VtuIntCellArray& a : g.cell_arrays) {
    vtkNew<vtkTypeInt32Array> array;
    array->SetName(a.name.c_str());
    array->SetNumberOfTuples(n);
    if (n > 0) std::memcpy(array->GetPointer(0), a.values.data(), a.values.size() * sizeof(std::int32_t));
    grid->GetCellData()->AddArray(array);
  }
  for (const VtuCellArray& a : g.cell_value_arrays) {
    vtkNew<vtkDoubleArray> array;
    array->SetName(a.name.c_str());
    array->SetNumberOfComponents(a.components);
    array->SetNumberOfTuples(n);
    if (!a.values.empty()) std::memcpy(array->GetPointer(0), a.values.data(), a.values.size() * sizeof(double));
    grid->GetCellData()->AddArray(array);
  }
  for (const VtuPointArray& a : g.point_arrays) {
    vtkNew<vtkDoubleArray> array;
    array->SetName(a.name.c_str());
    array->SetNumberOfComponents(a.components);
    array->SetNumberOfTuples(static_cast<vtkIdType>(g.points.size()));
    if (!a.values.empty()) std::memcpy(array->GetPointer(0), a.values.data(), a.values.size() * sizeof(double));
    grid->GetPointData()->AddArray(array);
  }

  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  detail::write_vtk_xml_atomic(path, writer, grid, "the unstructured grid");
}

TetGrid read_vtu(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IOError(fmt::format("{}: no such file", path.string()));
  detail::check_vtk_xml_array_types(path);
  vtkNew<detail::StringCheckedXmlReader<vtkXMLUnstructuredGridReader>> reader;
  detail::VtkMessages messages(reader);
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (!messages.errors.empty() || !grid)
    throw InvalidInputError(
        fmt::format("{}: VTK could not read the unstructured grid: {}", path.string(), messages.joined()));
  TetGrid g;
  const vtkIdType n_points = grid->GetNumberOfPoints();
  g.points.resize(static_cast<std::size_t>(n_points));
  for (vtkIdType i = 0; i < n_points; ++i) grid->GetPoint(i, &g.points[static_cast<std::size_t>(i)].x);
  const vtkIdType n_cells = grid->GetNumberOfCells();
  g.tets.resize(static_cast<std::size_t>(n_cells));
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < n_cells; ++c) {
    const int type = grid->GetCellType(c);
    if (type != VTK_TETRA)
      throw InvalidInputError(fmt::format("{}: cell {} has VTK type {}; only tetrahedra ({}) are read", path.string(),
                                          c, type, static_cast<int>(VTK_TETRA)));
    grid->GetCellPoints(c, ids);
    for (vtkIdType k = 0; k < 4; ++k)
      g.tets[static_cast<std::size_t>(c)][static_cast<std::size_t>(k)] = static_cast<std::int32_t>(ids->GetId(k));
  }
  vtkCellData* cell_data = grid->GetCellData();
  for (int a = 0; a < cell_data->GetNumberOfArrays(); ++a) {
    vtkDataArray* array = cell_data->GetArray(a);
    if (!array || !array->GetName()) continue;
    const int type = array->GetDataType();
    if (type == VTK_FLOAT || type == VTK_DOUBLE) {
      VtuCellArray out{array->GetName(), array->GetNumberOfComponents(), {}};
      out.values.resize(static_cast<std::size_t>(n_cells) * static_cast<std::size_t>(out.components));
      for (vtkIdType c = 0; c < n_cells; ++c)
        for (int k = 0; k < out.components; ++k)
          out.values[static_cast<std::size_t>(c) * static_cast<std::size_t>(out.components) +
                     static_cast<std::size_t>(k)] = array->GetComponent(c, k);
      g.cell_value_arrays.push_back(std::move(out));
      continue;
    }
    if (array->GetNumberOfComponents() != 1) continue;
    VtuIntCellArray out{array->GetName(), std::vector<std::int32_t>(static_cast<std::size_t>(n_cells))};
    for (vtkIdType c = 0; c < n_cells; ++c)
      out.values[static_cast<std::size_t>(c)] = static_cast<std::int32_t>(array->GetTuple1(c));
    g.cell_arrays.push_back(std::move(out));
  }
  vtkPointData* point_data = grid->GetPointData();
  for (int a = 0; a < point_data->GetNumberOfArrays(); ++a) {
    vtkDataArray* array = point_data->GetArray(a);
    if (!array || !array->GetName()) continue;
    VtuPointArray out{array->GetName(), array->GetNumberOfComponents(), {}};
    out.values.resize(static_cast<std::size_t>(n_points) * static_cast<std::size_t>(out.components));
    for (vtkIdType i = 0; i < n_points; ++i)
      for (int k = 0; k < out.components; ++k)
        out.values[static_cast<std::size_t>(i) * static_cast<std::size_t>(out.components) +
                   static_cast<std::size_t>(k)] = array->GetComponent(i, k);
    g.point_arrays.push_back(std::move(out));
  }
  return g;
}

}  // namespace ivorybill::io
