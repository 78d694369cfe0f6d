// The asymmetry picture: grey where the sides agree, the warm ramp on a disagreeing cap, the plane's
// dashed trace, the numbered region and the colour bar; a plane seen face-on draws no trace; bad input.
#include "qa/asymmetry_render.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include <fmt/format.h>

#include "qa/headless_display.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::qa {
namespace {

namespace support = ivorybill::qa::testing;

bool warm(Rgb8 c) { return c.r > 70 && c.r > c.g + 50 && c.r > c.b + 40; }  // orange to dark red, shaded
bool grey(Rgb8 c) { return std::abs(c.r - c.g) < 12 && std::abs(c.g - c.b) < 12 && c.r > 90; }
bool plane_blue(Rgb8 c) { return c.b > c.r + 80 && c.b > c.g + 40; }
std::string str(Rgb8 c) { return fmt::format("({}, {}, {})", c.r, c.g, c.b); }

// A sphere of radius 10 mm at the origin; a cap around +x (the specimen's left in the default axes)
// disagrees by 4 mm, the rest by 0.2 mm. Plane x = 0.
struct CapSphere {
  TriMesh mesh = support::make_sphere(10.0, {0, 0, 0}, 4);
  std::vector<double> distance;
  Plane plane{{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  CapSphere() {
    for (const auto& p : mesh.vertices) distance.push_back(p.x > 6.0 ? 4.0 : 0.2);
  }
};

class AsymmetryRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ensure_display(); }
  ivorybill::testing::ScratchDir dir;
  CapSphere s;
  AsymmetryRenderOptions options() const {
    AsymmetryRenderOptions o;
    o.render.width = 400, o.render.height = 300, o.render.view = View::dorsal;
    o.render.margin = 0.12;
    o.threshold_mm = 1.0;
    return o;
  }
};

// Dorsal view, default axes: anterior up, the left (+x) on the screen's left. Sphere centre at (200, 150),
// 10 mm = 0.76 * 150 = 114 px.
TEST_F(AsymmetryRender, CapIsWarmRestIsGreyPlaneIsDashedAcross) {
  const std::vector<AsymmetryMark> marks = {{{9.0, 0.0, 0.0}, "the cap, 4 mm"}};
  const AsymmetryRenderResult r = render_asymmetry_png(s.mesh, s.distance, s.plane, marks, options(), dir / "asym.png");
  support::keep_for_viewing(dir / "asym.png");
  const RgbImage im = read_png(dir / "asym.png");
  ASSERT_EQ(im.width, 400);
  EXPECT_TRUE(r.plane_drawn);
  EXPECT_DOUBLE_EQ(r.max_mm, 4.0);  // the 99th percentile, above twice the threshold
  const Rgb8 cap = im.at(200 - 95, 150 + 30), rest = im.at(200 + 60, 150 + 30);
  EXPECT_TRUE(warm(cap)) << str(cap);
  EXPECT_TRUE(grey(rest)) << str(rest);
  // The trace runs down the middle (x = 200 +- 2 px) in dashes: blue pixels in most 13-px stretches.
  int stretches_with_blue = 0, stretches = 0;
  for (int y0 = 60; y0 + 13 < 250; y0 += 13, ++stretches) {
    bool blue = false;
    for (int y = y0; y < y0 + 13 && !blue; ++y)
      for (int x = 197; x <= 203; ++x) blue |= plane_blue(im.at(x, y));
    stretches_with_blue += blue;
  }
  EXPECT_GE(stretches_with_blue, stretches - 1) << stretches_with_blue << " of " << stretches;
  // The region's number sits on a dark square at the cap's centroid (x = 9 mm: 200 - 103 px).
  int dark = 0;
  for (int y = 143; y <= 157; ++y)
    for (int x = 90; x <= 104; ++x) dark += im.at(x, y).r < 60;
  EXPECT_GT(dark, 60);
  // The colour bar: grey at its start, dark red at its end (140 px wide, 20 px from the right, rows 36..48).
  const int row = 300 - 42, x0 = 400 - 20 - 140, x1 = 400 - 20;
  EXPECT_TRUE(grey(im.at(x0 + 2, row))) << str(im.at(x0 + 2, row));
  EXPECT_TRUE(warm(im.at(x1 - 3, row))) << str(im.at(x1 - 3, row));
}

TEST_F(AsymmetryRender, ColoursFollowTheThreshold) {
  const glm::dvec3 below = asymmetry_colour(0.5, 1.0, 4.0), at = asymmetry_colour(1.0001, 1.0, 4.0),
                   top = asymmetry_colour(4.0, 1.0, 4.0);
  EXPECT_NEAR(below.r, below.b, 1e-12);  // grey
  EXPECT_GT(at.r, 0.95);                 // yellow just beyond the threshold
  EXPECT_GT(at.g, 0.8);
  EXPECT_LT(top.g, 0.05);  // dark red at the top
  EXPECT_GT(top.r, 0.45);
}

TEST_F(AsymmetryRender, PlaneSeenFaceOnDrawsNoTrace) {
  const Plane face_on{{0.0, 1.0, 0.0}, {0.0, 0.0, 0.0}};  // normal along the dorsal axis: toward the camera
  const AsymmetryRenderResult r = render_asymmetry_png(s.mesh, s.distance, face_on, {}, options(), dir / "face.png");
  EXPECT_FALSE(r.plane_drawn);
}

TEST_F(AsymmetryRender, BadInputsAreErrors) {
  std::vector<double> d = s.distance;
  d[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(render_asymmetry_png(s.mesh, d, s.plane, {}, options(), dir / "nan.png"), InvalidInputError);
  d.pop_back();
  try {
    render_asymmetry_png(s.mesh, d, s.plane, {}, options(), dir / "short.png");
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(fmt::format("{} distances for {} vertices", d.size(), d.size() + 1)));
  }
  EXPECT_THROW(render_asymmetry_png(TriMesh{}, {}, s.plane, {}, options(), dir / "empty.png"), NothingToRenderError);
  AsymmetryRenderOptions o = options();
  o.threshold_mm = 0.0;
  EXPECT_THAT(o.validate(), HasSubstr("threshold_mm"));
  EXPECT_THROW(render_asymmetry_png(s.mesh, s.distance, s.plane, {}, o, dir / "bad.png"), ConfigError);
  o = options();
  o.max_mm = 0.5;  // below the threshold
  EXPECT_THAT(o.validate(), HasSubstr("max_mm"));
}

}  // namespace
}  // namespace ivorybill::qa
