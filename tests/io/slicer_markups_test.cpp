#include "io/slicer_markups.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::io {
namespace {

using ::ivorybill::testing::ScratchDir;
using ::ivorybill::testing::write_text;

void expect_near(const glm::dvec3& a, const glm::dvec3& b) {
  EXPECT_NEAR(a.x, b.x, 1e-9);
  EXPECT_NEAR(a.y, b.y, 1e-9);
  EXPECT_NEAR(a.z, b.z, 1e-9);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "<no InvalidInputError>";
}

TEST(SlicerMarkups, MrkJsonRasIsConvertedToLps) {
  const std::string text = R"({"markups": [{"type": "Fiducial", "coordinateSystem": "RAS",
    "controlPoints": [{"label": "l_humerus", "position": [10.5, -20.0, 30.0]},
                      {"label": "skull", "position": [-1, 2, 3]}]}]})";
  const auto pts = parse_mrk_json(text, "a.mrk.json");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0].label, "l_humerus");
  expect_near(pts[0].position, {-10.5, 20.0, 30.0});
  EXPECT_EQ(pts[1].label, "skull");
  expect_near(pts[1].position, {1, -2, 3});
}

TEST(SlicerMarkups, MrkJsonLpsIsKept) {
  const auto pts = parse_mrk_json(
      R"({"markups": [{"coordinateSystem": "LPS", "controlPoints": [{"label": "a", "position": [1, 2, 3]}]}]})", "x");
  ASSERT_EQ(pts.size(), 1u);
  expect_near(pts[0].position, {1, 2, 3});
}

TEST(SlicerMarkups, FcsvHeaderSelectsTheFrame) {
  const std::string header_ras =
      "# Markups fiducial file version = 4.11\n# CoordinateSystem = 0\n"
      "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n";
  const std::string rows =
      "vtkMRMLMarkupsFiducialNode_0,1.5,2,3,0,0,0,1,1,1,0,l_ulna,,\r\n"
      "vtkMRMLMarkupsFiducialNode_1,-4,5,6,0,0,0,1,1,1,0,furcula,,\n";
  auto pts = parse_fcsv(header_ras + rows, "p.fcsv");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0].label, "l_ulna");
  expect_near(pts[0].position, {-1.5, -2, 3});
  EXPECT_EQ(pts[1].label, "furcula");
  expect_near(pts[1].position, {4, -5, 6});
  for (const char* lps : {"1", "LPS"}) {
    pts = parse_fcsv(std::string("# CoordinateSystem = ") + lps + "\n" + rows, "p.fcsv");
    expect_near(pts[0].position, {1.5, 2, 3});
  }
}

TEST(SlicerMarkups, WrittenFileReadsBackThroughTheDispatcher) {
  ScratchDir dir;
  const std::vector<MarkupPoint> pts = {{"l_elbow", {1.25, -2.5, 3.0}}, {"r_elbow", {-1.25, -2.5, 3.0}}};
  write_mrk_json(dir / "joints.mrk.json", pts, "joint centres");
  const auto back = read_slicer_markups(dir / "joints.mrk.json");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].label, "r_elbow");
  expect_near(back[0].position, pts[0].position);
  expect_near(back[1].position, pts[1].position);
  write_text(dir / "p.fcsv", "# CoordinateSystem = RAS\nid,1,2,3,0,0,0,1,1,1,0,skull,,\n");
  const auto f = read_slicer_markups(dir / "p.fcsv");
  ASSERT_EQ(f.size(), 1u);
  expect_near(f[0].position, {-1, -2, 3});
}

// As for the raw sidecar (found by fuzzing): nlohmann::json's out_of_range for 1e999 is an InvalidInputError.
TEST(SlicerMarkups, NumberBeyondADoubleIsInvalidJson) {
  const std::string m = error_of([] {
    parse_mrk_json(R"({"markups": [{"controlPoints": [{"label": "a", "position": [1e999, 0, 0]}]}]})", "p.mrk.json");
  });
  EXPECT_NE(m.find("p.mrk.json: not valid JSON"), std::string::npos) << m;
  EXPECT_NE(m.find("number overflow parsing '1e999'"), std::string::npos) << m;
}

TEST(SlicerMarkups, BadInputNamesFileFieldAndValue) {
  std::string m = error_of([] { parse_fcsv("# CoordinateSystem = IJK\n", "p.fcsv"); });
  EXPECT_NE(m.find("p.fcsv:1"), std::string::npos) << m;
  EXPECT_NE(m.find("IJK"), std::string::npos) << m;
  m = error_of([] { parse_fcsv("# c\nid,1,abc,3,0,0,0,1,1,1,0,skull,,\n", "p.fcsv"); });
  EXPECT_NE(m.find("p.fcsv:2"), std::string::npos) << m;
  EXPECT_NE(m.find("column y"), std::string::npos) << m;
  EXPECT_NE(m.find("'abc'"), std::string::npos) << m;
  m = error_of([] { parse_fcsv("id,1,nan,3\n", "p.fcsv"); });
  EXPECT_NE(m.find("nan"), std::string::npos) << m;
  m = error_of(
      [] { parse_mrk_json(R"({"markups":[{"controlPoints":[{"label":"a","position":[1,"x",3]}]}]})", "m.json"); });
  EXPECT_NE(m.find("m.json"), std::string::npos) << m;
  EXPECT_NE(m.find("markups[0].controlPoints[0].position[1]"), std::string::npos) << m;
  m = error_of([] { parse_mrk_json(R"({"markups":[{"coordinateSystem":"XYZ","controlPoints":[]}]})", "m.json"); });
  EXPECT_NE(m.find("XYZ"), std::string::npos) << m;
  m = error_of([] { parse_mrk_json("{\"markups\": [", "m.json"); });
  EXPECT_NE(m.find("not valid JSON"), std::string::npos) << m;
  m = error_of([] { parse_mrk_json(R"({"markups":[{"controlPoints":[]}]})", "m.json"); });
  EXPECT_NE(m.find("no control points"), std::string::npos) << m;
  ScratchDir dir;
  write_text(dir / "a.txt", "x");
  m = error_of([&] { read_slicer_markups(dir / "a.txt"); });
  EXPECT_NE(m.find(".fcsv"), std::string::npos) << m;
}

}  // namespace
}  // namespace ivorybill::io
