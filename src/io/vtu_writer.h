// VTK XML unstructured grids (.vtu) of linear tetrahedra: written with vtkXMLUnstructuredGridWriter (appended,
// zlib-compressed, float64 points) to a temporary file renamed into place, so a reader never sees half a file;
// read back with vtkXMLUnstructuredGridReader. Plain arrays, so io needs no FEM types: a FEM model's element
// set index goes in as the integer cell array "region", per-node results (displacements) as point arrays.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::io {

struct VtuIntCellArray {
  std::string name;                  // "region"
  std::vector<std::int32_t> values;  // one per tetrahedron
};

struct VtuCellArray {
  std::string name;  // "von_mises_mpa"
  int components = 1;
  std::vector<double> values;  // components per tetrahedron, interleaved
};

struct VtuPointArray {
  std::string name;  // "displacement"
  int components = 1;
  std::vector<double> values;  // components per point, interleaved
};

struct TetGrid {
  std::vector<glm::dvec3> points;
  std::vector<std::array<std::int32_t, 4>> tets;  // VTK_TETRA order: positive volume for (1-0, 2-0, 3-0)
  std::vector<VtuIntCellArray> cell_arrays;
  std::vector<VtuCellArray> cell_value_arrays;  // float64 per tetrahedron (element results)
  std::vector<VtuPointArray> point_arrays;
};

// Throws InvalidInputError for a tetrahedron naming a point out of range or an array of the wrong length
// (naming the array, its length and the one expected), IOError when the file cannot be written (nothing of it
// is left behind).
void write_vtu(const std::filesystem::path& path, const TetGrid& grid);

// Throws IOError for a missing file and InvalidInputError for one VTK cannot read or one with cells other than
// tetrahedra (the first such cell and its VTK type). Integer cell arrays come back as cell_arrays, floating-point
// ones as cell_value_arrays; point arrays come back as doubles.
TetGrid read_vtu(const std::filesystem::path& path);

}  // namespace ivorybill::io
