#include "io/mesh_writer.h"

#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::io {
namespace {

// An axis-aligned box far from the origin with non-representable-in-float coordinates, plus a
// tetrahedron: 12 vertices, 16 triangles, two components.
TriMesh fixture_mesh() {
  TriMesh m;
  const glm::dvec3 o(100.123456789, -20.5, 3.3), s(1.1, 2.2, 3.3);
  for (int k = 0; k < 8; ++k) m.vertices.push_back(o + s * glm::dvec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  m.vertices.insert(m.vertices.end(), {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  m.triangles.insert(m.triangles.end(), {{8, 10, 9}, {8, 9, 11}, {8, 11, 10}, {9, 10, 11}});
  return m;
}

bool no_temporaries(const std::filesystem::path& folder) {
  for (const auto& e : std::filesystem::directory_iterator(folder))
    if (e.path().string().find(".tmp") != std::string::npos) return false;
  return true;
}

class MeshRoundTrip : public ::testing::TestWithParam<MeshFormat> {};

TEST_P(MeshRoundTrip, CountsPositionsAndTriangles) {
  ivorybill::testing::ScratchDir dir;
  const TriMesh mesh = fixture_mesh();
  const auto path = dir / ("mesh." + to_string(GetParam()));
  write_mesh(path, mesh, GetParam(), {{"frame", "LPS"}, {"units", "mm"}});
  EXPECT_TRUE(no_temporaries(dir.path()));
  MeshMetadata metadata;
  const TriMesh back = read_mesh(path, &metadata);
  EXPECT_EQ(metadata, (MeshMetadata{{"frame", "LPS"}, {"units", "mm"}}));
  ASSERT_EQ(back.vertex_count(), mesh.vertex_count());
  ASSERT_EQ(back.triangle_count(), mesh.triangle_count());
  // VTK reads STL, PLY and OBJ as float32 (STL is a soup re-welded by VTK, so vertex order may differ:
  // compare triangle corners). VTP is exact.
  const double tolerance = GetParam() == MeshFormat::vtp ? 1e-12 : 1e-4;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_LT(glm::length(back.vertices[back.triangles[f][k]] - mesh.vertices[mesh.triangles[f][k]]), tolerance)
          << "triangle " << f << " corner " << k;
}

INSTANTIATE_TEST_SUITE_P(Formats, MeshRoundTrip,
                         ::testing::Values(MeshFormat::vtp, MeshFormat::stl, MeshFormat::ply, MeshFormat::obj),
                         [](const auto& info) { return to_string(info.param); });

TEST(MeshWriter, MetadataIsReadableTextInTheUncompressedHeaders) {
  ivorybill::testing::ScratchDir dir;
  for (auto format : {MeshFormat::stl, MeshFormat::ply, MeshFormat::obj}) {
    const auto path = dir / ("m." + to_string(format));
    write_mesh(path, fixture_mesh(), format, {{"frame", "LPS"}, {"units", "mm"}});
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(bytes.find("LPS"), std::string::npos) << to_string(format);
    EXPECT_NE(bytes.find("mm"), std::string::npos) << to_string(format);
  }
}

TEST(MeshWriter, EmptyMeshIsNotWritten) {
  ivorybill::testing::ScratchDir dir;
  for (auto format : {MeshFormat::vtp, MeshFormat::stl, MeshFormat::ply, MeshFormat::obj}) {
    const auto path = dir / ("empty." + to_string(format));
    EXPECT_THROW(write_mesh(path, TriMesh{}, format), InvalidInputError);
    EXPECT_FALSE(std::filesystem::exists(path));
  }
  EXPECT_TRUE(no_temporaries(dir.path()));
  TriMesh bad = fixture_mesh();
  bad.triangles[0][1] = 99;
  EXPECT_THROW(write_mesh(dir / "bad.ply", bad, MeshFormat::ply), InvalidInputError);
}

TEST(MeshWriter, ReplacesAnExistingFileAtomically) {
  ivorybill::testing::ScratchDir dir;
  const auto path = dir / "skin.vtp";
  ivorybill::testing::write_text(path, "old");
  write_mesh(path, fixture_mesh(), MeshFormat::vtp);
  EXPECT_EQ(read_mesh(path).triangle_count(), 16u);
  EXPECT_TRUE(no_temporaries(dir.path()));
}

TEST(MeshWriter, UnwritableFolderIsAnIOError) {
  EXPECT_THROW(write_mesh("/nonexistent-folder/x.vtp", fixture_mesh(), MeshFormat::vtp), IOError);
  EXPECT_THROW(write_mesh("/nonexistent-folder/x.stl", fixture_mesh(), MeshFormat::stl), IOError);
}

TEST(MeshFormatNames, ParseAndErrors) {
  EXPECT_EQ(parse_mesh_format("PLY"), MeshFormat::ply);
  EXPECT_EQ(parse_mesh_format(".obj"), MeshFormat::obj);
  try {
    parse_mesh_format("gltf");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("vtp, stl, ply, obj"), std::string::npos);
  }
  EXPECT_THROW(read_mesh("/nonexistent.vtp"), IOError);
  ivorybill::testing::ScratchDir dir;
  ivorybill::testing::write_text(dir / "junk.vtp", "not xml at all");
  EXPECT_THROW(read_mesh(dir / "junk.vtp"), InvalidInputError);
  ivorybill::testing::write_text(dir / "mesh.gltf", "{}");
  EXPECT_THROW(read_mesh(dir / "mesh.gltf"), InvalidInputError);
}

// Found by fuzzing (tests/fuzz/fuzz_vtp.cpp): VTK 9.1's XML reader dereferences a null array, and the process
// dies, when a field-data Array has a type VTK does not know. The types are checked before VTK reads the file.
TEST(MeshReader, UnknownArrayTypeIsAnErrorNotACrash) {
  ivorybill::testing::ScratchDir dir;
  const std::string polydata =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
      "<PolyData>\n<FieldData><Array type=\"TYPE\" Name=\"frame\" NumberOfTuples=\"1\" format=\"ascii\">76 80 83 0"
      "</Array></FieldData>\n<Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\">\n<Points><DataArray type=\"Float64\" "
      "NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray></Points>\n<Polys><DataArray "
      "type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2</DataArray><DataArray type=\"Int64\" "
      "Name=\"offsets\" format=\"ascii\">3</DataArray></Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  auto with_type = [&](const std::string& type) {
    std::string text = polydata;
    text.replace(text.find("TYPE"), 4, type);
    return text;
  };
  ivorybill::testing::write_text(dir / "bad_type.vtp", with_type("Stryng"));
  try {
    read_mesh(dir / "bad_type.vtp");
    ADD_FAILURE() << "an Array of type Stryng was read";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_type.vtp: the <Array> at byte 110 has type=\"Stryng\""),
              std::string::npos)
        << e.what();
  }
  VertexArrays arrays;
  EXPECT_THROW(read_vtp_with_arrays(dir / "bad_type.vtp", arrays), InvalidInputError);
  std::string untyped = polydata;
  untyped.replace(untyped.find("type=\"TYPE\" "), 12, "");
  ivorybill::testing::write_text(dir / "no_type.vtp", untyped);
  EXPECT_THROW(read_mesh(dir / "no_type.vtp"), InvalidInputError);
  // Found by fuzzing too: more strings in an ASCII String array than NumberOfTuples says made VTK write past
  // the array (ASan: heap-buffer-overflow in vtkXMLReader::ReadArrayValues); every encoding is tested below.
  std::string two_strings = with_type("String");
  two_strings.replace(two_strings.find("76 80 83 0"), 10, "76 8 0 83 0");
  ivorybill::testing::write_text(dir / "two_strings.vtp", two_strings);
  try {
    read_mesh(dir / "two_strings.vtp");
    ADD_FAILURE() << "two strings for one tuple were read";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds more than its 1 strings"), std::string::npos) << e.what();
  }
  // The same file with a String array is read, with the array as metadata.
  ivorybill::testing::write_text(dir / "good.vtp", with_type("String"));
  MeshMetadata metadata;
  const TriMesh mesh = read_mesh(dir / "good.vtp", &metadata);
  EXPECT_EQ(mesh.vertices.size(), 3u);
  EXPECT_EQ(mesh.triangles.size(), 1u);
  ASSERT_EQ(metadata.size(), 1u);
  EXPECT_EQ(metadata[0].first, "frame");
  EXPECT_EQ(metadata[0].second, "LPS");
}

// Found by fuzzing (fuzz_vtp, a 600 s run): VTK 9.1 reads a String array as ASCII under any format but "binary"
// (format="ascki" here), and writes past the array for every encoding (ASan: heap-buffer-overflow in
// vtkXMLReader::ReadArrayValues). The reader reads String arrays into room for VTK's overshoot, so every
// encoding, and point-data String arrays, are refused when the count is wrong.
TEST(MeshReader, StringArrayOfTheWrongLengthIsRefusedInEveryEncoding) {
  ivorybill::testing::ScratchDir dir;
  auto polydata = [](const std::string& field, const std::string& point_data, const std::string& appended) {
    return "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\">\n<PolyData>\n<FieldData>" +
           field + "</FieldData>\n<Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\">\n<PointData>" + point_data +
           "</PointData>\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 "
           "0 0 1 0</DataArray></Points>\n<Polys><DataArray type=\"Int64\" Name=\"connectivity\" "
           "format=\"ascii\">0 1 2</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">3"
           "</DataArray></Polys>\n</Piece>\n</PolyData>\n" +
           (appended.empty() ? "" : "<AppendedData encoding=\"raw\">\n_" + appended + "\n</AppendedData>\n") +
           "</VTKFile>\n";
  };
  auto field_array = [](const std::string& attributes, const std::string& content) {
    return "<Array type=\"String\" Name=\"frame\" NumberOfTuples=\"1\" " + attributes + ">" + content + "</Array>";
  };
  // Two 0-terminated strings, "L\b" and "S", where NumberOfTuples says one; 8 bytes of little-endian length first
  // in the binary and appended encodings.
  const std::string two_strings("L\b\0S\0", 5);
  const std::string with_length = std::string("\x05\0\0\0\0\0\0\0", 8) + two_strings;
  const std::string two_strings_base64 = "BQAAAAAAAABMCABTAA==";  // base64 of with_length
  struct Case {
    const char* name;
    std::string text;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"ascki.vtp", polydata(field_array("format=\"ascki\"", "76 8 0 83 0"), "", ""),
       "the String array 'frame' holds more than its 1 strings"},
      {"no_format.vtp", polydata(field_array("", "76 8 0 83 0"), "", ""),
       "the String array 'frame' holds more than its 1 strings"},
      {"binary.vtp", polydata(field_array("format=\"binary\"", two_strings_base64), "", ""),
       "the String array 'frame' holds more than its 1 strings"},
      {"appended.vtp",
       polydata("<Array type=\"String\" Name=\"frame\" NumberOfTuples=\"1\" format=\"appended\" offset=\"0\"/>", "",
                with_length),
       "the String array 'frame' holds more than its 1 strings"},
      {"point_data_more.vtp",
       polydata("", "<DataArray type=\"String\" Name=\"names\" format=\"ascii\">65 0 66 0 67 0 68 0</DataArray>", ""),
       "the String array 'names' holds more than its 3 strings"},
      {"point_data_fewer.vtp",
       polydata("", "<DataArray type=\"String\" Name=\"names\" format=\"ascii\">65 0 66 0</DataArray>", ""),
       "the String array 'names' cannot be read as its 3 strings"},
  };
  for (const Case& c : cases) {
    ivorybill::testing::write_text(dir / c.name, c.text);
    try {
      read_mesh(dir / c.name);
      ADD_FAILURE() << c.name << " was read";
    } catch (const InvalidInputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << c.name << ": " << e.what();
    }
    VertexArrays arrays;
    EXPECT_THROW(read_vtp_with_arrays(dir / c.name, arrays), InvalidInputError) << c.name;
  }
  // Strings of the right number are read, in each encoding, and point-data String arrays are left alone.
  const std::string one_string = std::string("\x04\0\0\0\0\0\0\0", 8) + std::string("LPS\0", 4);
  const std::vector<std::pair<const char*, std::string>> good = {
      {"ascki_good.vtp", polydata(field_array("format=\"ascki\"", "76 80 83 0"), "", "")},
      {"binary_good.vtp", polydata(field_array("format=\"binary\"", "BAAAAAAAAABMUFMA"), "", "")},
      {"appended_good.vtp",
       polydata("<Array type=\"String\" Name=\"frame\" NumberOfTuples=\"1\" format=\"appended\" offset=\"0\"/>",
                "<DataArray type=\"String\" Name=\"names\" format=\"ascii\">65 0 66 0 67 0</DataArray>", one_string)},
  };
  for (const auto& [name, text] : good) {
    ivorybill::testing::write_text(dir / name, text);
    MeshMetadata metadata;
    const TriMesh mesh = read_mesh(dir / name, &metadata);
    EXPECT_EQ(mesh.triangles.size(), 1u) << name;
    EXPECT_EQ(metadata, (MeshMetadata{{"frame", "LPS"}})) << name;
  }
}

}  // namespace
}  // namespace ivorybill::io

namespace ivorybill::io {
namespace {

TEST(VertexArrays, WrittenAndReadBackWithTheMesh) {
  ivorybill::testing::ScratchDir dir;
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const VertexArrays arrays = {{"l_elbow", {0.0f, 0.25f, 0.5f, 1.0f}}, {"l_wrist", {1.0f, 0.75f, 0.5f, 0.0f}}};
  write_vtp_with_arrays(dir / "w.vtp", m, arrays, {{"units", "mm"}});
  VertexArrays back;
  const TriMesh m2 = read_vtp_with_arrays(dir / "w.vtp", back);
  EXPECT_EQ(m2.vertices, m.vertices);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].first, "l_elbow");
  EXPECT_EQ(back[1].second, arrays[1].second);
  EXPECT_THROW(write_vtp_with_arrays(dir / "bad.vtp", m, {{"x", {1.0f}}}), InvalidInputError);
  EXPECT_THROW(write_vtp_with_arrays(dir / "dup.vtp", m, {{"x", {1, 2, 3, 4}}, {"x", {1, 2, 3, 4}}}),
               InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.vtp"));
}

}  // namespace
}  // namespace ivorybill::io
