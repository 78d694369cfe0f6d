// The .vtu writer and reader: a round trip keeps float64 points bit for bit, the tetrahedra, the "region" cell
// array and a 3-component point array; the file is VTK_TETRA cells; bad grids and other cell types are named.
#include "io/vtu_writer.h"

#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::io {
namespace {

using ::testing::HasSubstr;

// Two tetrahedra sharing a face, far from the origin with coordinates float cannot hold.
TetGrid two_tets() {
  TetGrid g;
  const glm::dvec3 o(100.123456789, -20.5, 3.3);
  g.points = {o, o + glm::dvec3(1.1, 0, 0), o + glm::dvec3(0, 2.2, 0), o + glm::dvec3(0, 0, 3.3),
              o + glm::dvec3(1.1, 2.2, 3.3 + 1e-9)};
  g.tets = {{0, 1, 2, 3}, {1, 4, 2, 3}};
  g.cell_arrays = {{"region", {0, 1}}};
  g.cell_value_arrays = {{"von_mises_mpa", 1, {0.25, 1.0 / 3.0}}, {"stretch", 3, {1, 1.5, 2, 0.9, 1, 1e-12}}};
  std::vector<double> u;
  for (std::size_t i = 0; i < g.points.size(); ++i) u.insert(u.end(), {0.1 * i, -0.3 / (i + 1), 1e-7 * i});
  g.point_arrays = {{"displacement", 3, u}, {"temperature", 1, {1, 2, 3, 4, 5.5}}};
  return g;
}

TEST(VtuWriter, RoundTripIsExactAndTheCellsAreTetrahedra) {
  ivorybill::testing::ScratchDir dir;
  const TetGrid g = two_tets();
  write_vtu(dir / "grid.vtu", g);
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename(), "grid.vtu") << "left behind: " << e.path();
  const TetGrid r = read_vtu(dir / "grid.vtu");
  ASSERT_EQ(r.points.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(r.points[i], g.points[i]) << i;  // float64: bit-identical
  EXPECT_EQ(r.tets, g.tets);
  ASSERT_EQ(r.cell_arrays.size(), 1u);
  EXPECT_EQ(r.cell_arrays[0].name, "region");
  EXPECT_EQ(r.cell_arrays[0].values, (std::vector<std::int32_t>{0, 1}));
  ASSERT_EQ(r.cell_value_arrays.size(), 2u);
  EXPECT_EQ(r.cell_value_arrays[0].name, "von_mises_mpa");
  EXPECT_EQ(r.cell_value_arrays[0].values, g.cell_value_arrays[0].values);  // float64: bit-identical
  EXPECT_EQ(r.cell_value_arrays[1].components, 3);
  EXPECT_EQ(r.cell_value_arrays[1].values, g.cell_value_arrays[1].values);
  ASSERT_EQ(r.point_arrays.size(), 2u);
  EXPECT_EQ(r.point_arrays[0].name, "displacement");
  EXPECT_EQ(r.point_arrays[0].components, 3);
  EXPECT_EQ(r.point_arrays[0].values, g.point_arrays[0].values);
  EXPECT_EQ(r.point_arrays[1].values, g.point_arrays[1].values);
  // The header says what a viewer sees: an UnstructuredGrid of 5 points and 2 cells.
  std::ifstream in(dir / "grid.vtu");
  std::string head(512, '\0');
  in.read(head.data(), 512);
  EXPECT_THAT(head, HasSubstr("type=\"UnstructuredGrid\""));
  EXPECT_THAT(head, HasSubstr("NumberOfPoints=\"5\""));
  EXPECT_THAT(head, HasSubstr("NumberOfCells=\"2\""));
}

TEST(VtuWriter, BadGridsAndBadFilesAreNamed) {
  ivorybill::testing::ScratchDir dir;
  TetGrid g = two_tets();
  g.tets[1][1] = 5;
  try {
    write_vtu(dir / "bad.vtu", g);
    ADD_FAILURE() << "a tetrahedron naming point 5 of 5 was written";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tetrahedron 1 names point 5 of 5"));
  }
  g = two_tets();
  g.cell_arrays[0].values.pop_back();
  EXPECT_THROW(write_vtu(dir / "bad.vtu", g), InvalidInputError);
  g = two_tets();
  g.cell_value_arrays[1].values.pop_back();
  try {
    write_vtu(dir / "bad.vtu", g);
    ADD_FAILURE() << "a cell array one value short was written";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cell array 'stretch' has 5 values of 3 components for 2 tetrahedra"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.vtu"));
  EXPECT_THROW(write_vtu(dir / "no_such_folder" / "x.vtu", two_tets()), IOError);
  EXPECT_THROW(read_vtu(dir / "missing.vtu"), IOError);
  ivorybill::testing::write_text(dir / "junk.vtu", "<VTKFile type=\"UnstructuredGrid\"><Unstructured");
  EXPECT_THROW(read_vtu(dir / "junk.vtu"), InvalidInputError);
  // A type VTK does not know crashes VTK 9.1's XML reader; it is refused first (vtk_xml_io.h).
  ivorybill::testing::write_text(dir / "float128.vtu",
                                 "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n"
                                 "<UnstructuredGrid><FieldData><Array type=\"Float128\" Name=\"t\" "
                                 "NumberOfTuples=\"1\" format=\"ascii\">1</Array></FieldData></UnstructuredGrid>"
                                 "</VTKFile>\n");
  try {
    read_vtu(dir / "float128.vtu");
    ADD_FAILURE() << "a Float128 array was read";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("float128.vtu: the <Array> at byte 99 has type=\"Float128\""));
  }
  // A triangle cell: the reader takes tetrahedra only.
  ivorybill::testing::write_text(
      dir / "tri.vtu",
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "<UnstructuredGrid><Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">\n"
      "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray>"
      "</Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2</DataArray>\n"
      "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">3</DataArray>\n"
      "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">5</DataArray></Cells>\n"
      "</Piece></UnstructuredGrid></VTKFile>\n");
  try {
    read_vtu(dir / "tri.vtu");
    ADD_FAILURE() << "a triangle was read as a tetrahedron";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cell 0 has VTK type 5"));
  }
}

}  // namespace
}  // namespace ivorybill::io
