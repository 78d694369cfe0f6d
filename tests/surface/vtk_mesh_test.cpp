#include "surface/vtk_mesh.h"

#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>

#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

TEST(VtkMesh, RoundTripKeepsPositionsAndTriangles) {
  const TriMesh mesh = testing::icosphere({{100.25, -3.5, 7.125}, 4.0}, 2);
  vtkSmartPointer<vtkPolyData> pd = to_vtk_polydata(mesh);
  EXPECT_EQ(pd->GetNumberOfPoints(), static_cast<vtkIdType>(mesh.vertices.size()));
  EXPECT_EQ(pd->GetNumberOfPolys(), static_cast<vtkIdType>(mesh.triangles.size()));
  const TriMesh back = from_vtk_polydata(pd);
  EXPECT_EQ(back.vertices, mesh.vertices);
  EXPECT_EQ(back.triangles, mesh.triangles);
}

TEST(VtkMesh, QuadsAreFanTriangulated) {
  vtkNew<vtkPoints> points;
  points->InsertNextPoint(0, 0, 0);
  points->InsertNextPoint(1, 0, 0);
  points->InsertNextPoint(1, 1, 0);
  points->InsertNextPoint(0, 1, 0);
  vtkNew<vtkCellArray> polys;
  const vtkIdType quad[4] = {0, 1, 2, 3};
  polys->InsertNextCell(4, quad);
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetPolys(polys);
  const TriMesh m = from_vtk_polydata(pd);
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[1], (std::array<std::int32_t, 3>{0, 2, 3}));
}

}  // namespace
}  // namespace ivorybill::surface
