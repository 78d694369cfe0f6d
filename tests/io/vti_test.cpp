#include "io/vti.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

// VTK XML as vtkXMLImageDataWriter writes it (VTK 9.1): Direction row-major, so its columns are the
// i, j, k axes: for i toward +P and j toward -L the rows are (0 -1 0), (1 0 0), (0 0 1).
// The extent starts at (2, 0, 1) to check that the origin moves to the first voxel.
std::string vti_head(const std::string& type = "Int16", const std::string& extra_vtkfile = "") {
  // Origin such that voxel (2, 0, 1) is at (10, -20, 30): O = p - D (s ⊙ (2, 0, 1)) = (10, -21, 28).
  return "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt32\"" +
         extra_vtkfile +
         ">\n"
         "  <ImageData WholeExtent=\"2 5 0 2 1 2\" Origin=\"10 -21 28\" Spacing=\"0.5 0.75 2\" "
         "Direction=\"0 -1 0 1 0 0 0 0 1\">\n"
         "  <Piece Extent=\"2 5 0 2 1 2\">\n"
         "    <PointData Scalars=\"ct\">\n"
         "      <DataArray type=\"" +
         type + "\" Name=\"ct\" format=\"";
}

std::string ascii_vti() {
  std::string values;
  for (auto v : known_voxels()) values += std::to_string(v) + " ";
  return vti_head() + "ascii\">\n" + values +
         "\n      </DataArray>\n    </PointData>\n    <CellData>\n    </CellData>\n"
         "  </Piece>\n  </ImageData>\n</VTKFile>\n";
}

std::string appended_vti(const std::string& payload_override = "", bool cut = false) {
  std::string data = encode<std::int16_t>(known_voxels());
  std::string payload =
      encode<std::uint32_t>(std::vector<std::uint32_t>{static_cast<std::uint32_t>(data.size())}) + data;
  if (!payload_override.empty()) payload = payload_override;
  std::string head = vti_head() +
                     "appended\" offset=\"0\"/>\n    </PointData>\n  </Piece>\n  </ImageData>\n"
                     "  <AppendedData encoding=\"raw\">\n   _";
  // A file cut off in the middle of its voxel data.
  if (cut) return head + payload.substr(0, payload.size() / 2);
  return head + payload + "\n  </AppendedData>\n</VTKFile>\n";
}

TEST(Vti, AsciiGivesValuesAndGeometryWithExtentOffset) {
  testing::ScratchDir dir;
  write_file(dir / "a.vti", ascii_vti());
  VolumeHeader h = read_vti_header(dir / "a.vti");
  expect_geometry_near(h.geometry, known_geometry());
  ReadResult r = read_vti(dir / "a.vti");
  expect_known_voxels(r.volume);
  expect_geometry_near(r.volume.geometry, known_geometry());
}

TEST(Vti, AppendedRaw) {
  testing::ScratchDir dir;
  write_file(dir / "b.vti", appended_vti());
  ReadResult r = read_vti(dir / "b.vti");
  expect_known_voxels(r.volume);
  EXPECT_EQ(r.header.scalar_type, "int16");
}

TEST(Vti, TruncatedAppendedDataIsCaughtBeforeVtk) {
  testing::ScratchDir dir;
  write_file(dir / "t.vti", appended_vti("", true));
  expect_error<InvalidInputError>([&] { read_vti_header(dir / "t.vti"); }, {"t.vti", "truncated", "48 bytes"});
}

TEST(Vti, VtkErrorsBecomeInvalidInputError) {
  testing::ScratchDir dir;
  // Well-formed header, broken XML body: VTK's parser fails, and its message must reach the exception.
  std::string broken = ascii_vti();
  broken = broken.substr(0, broken.find("</DataArray>")) + "<<<garbage";
  write_file(dir / "x.vti", broken);
  std::string what = expect_error<InvalidInputError>([&] { read_vti(dir / "x.vti"); }, {"x.vti", "VTK could not read"});
  EXPECT_GT(what.size(), 40u);
}

TEST(Vti, WrongTypeAndCellDataAreNamed) {
  testing::ScratchDir dir;
  std::string s = ascii_vti();
  s.replace(s.find("type=\"ImageData\""), 16, "type=\"PolyData\"");
  write_file(dir / "p.vti", s);
  expect_error<InvalidInputError>([&] { read_vti(dir / "p.vti"); }, {"p.vti", "type is \"PolyData\""});
  s = ascii_vti();
  s.replace(s.find("Int16"), 5, "Int64");
  write_file(dir / "i.vti", s);
  expect_error<InvalidInputError>([&] { read_vti(dir / "i.vti"); }, {"i.vti", "type \"Int64\""});
}

// Found by fuzzing (fuzz_vtp): VTK 9.1 writes past a String array holding more strings than its size, here a
// field-data one read as ASCII under a format that is not "ascii"; the reader refuses it instead.
TEST(Vti, StringArrayWithMoreStringsThanItsSizeIsRefused) {
  testing::ScratchDir dir;
  std::string s = ascii_vti();
  s.insert(s.find("  <Piece"),
           "  <FieldData><Array type=\"String\" Name=\"note\" NumberOfTuples=\"1\" format=\"ascki\">76 8 0 83 0"
           "</Array></FieldData>\n");
  write_file(dir / "s.vti", s);
  expect_error<InvalidInputError>([&] { read_vti(dir / "s.vti"); },
                                  {"s.vti", "the String array 'note' holds more than its 1 strings"});
  s.replace(s.find("76 8 0 83 0"), 11, "76 80 83 0");
  write_file(dir / "good.vti", s);
  expect_known_voxels(read_vti(dir / "good.vti").volume);
}

TEST(Vti, MemoryLimitIsCheckedBeforeVtkAllocates) {
  testing::ScratchDir dir;
  std::string s = ascii_vti();
  s.replace(s.find("WholeExtent=\"2 5 0 2 1 2\""), 25, "WholeExtent=\"0 2047 0 2047 0 2047\"");
  write_file(dir / "m.vti", s);
  ReadOptions o;
  o.memory_limit_bytes = 1u << 30;
  expect_error<ResourceError>([&] { read_vti(dir / "m.vti", o); }, {"m.vti", "needs", "1.07 GB"});
}

}  // namespace
}  // namespace ivorybill::io
