// TriMesh <-> vtkPolyData. Vertices go to vtkPoints as doubles (a straight memory copy: glm::dvec3 is three
// packed doubles); triangles to a vtkCellArray with 32-bit storage (a straight copy of the index array).
// Polygons with more than three corners coming from VTK are fan-triangulated; lines, vertices and strips
// are ignored (isosurface, smoothing and decimation filters produce triangles only).
#pragma once

#include <vtkSmartPointer.h>

#include "core/tri_mesh.h"

class vtkPolyData;

namespace ivorybill::surface {

// Positions are copied unchanged (mm LPS stays mm LPS).
vtkSmartPointer<vtkPolyData> to_vtk_polydata(const TriMesh& mesh);

// Points and polygons of `polydata`; InvalidInputError on a polygon index outside the points or more than
// 2^31 - 1 points.
TriMesh from_vtk_polydata(vtkPolyData* polydata);

}  // namespace ivorybill::surface
