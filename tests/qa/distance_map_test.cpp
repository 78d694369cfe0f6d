#include "qa/distance_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>

#include <fmt/format.h>

#include "qa/headless_display.h"
#include "qa/image_difference.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::qa {
namespace {

namespace support = ivorybill::qa::testing;

bool yellowish(Rgb8 c) { return c.r > c.b + 60 && c.g > c.b + 60; }  // viridis top
bool purplish(Rgb8 c) { return c.b > c.g + 30 && c.r > c.g + 20; }   // viridis bottom
bool reddish(Rgb8 c) { return c.r > c.g + 60 && c.r > c.b + 40; }
bool bluish(Rgb8 c) { return c.b > c.r + 40 && c.b > c.g + 20; }
bool greyish(Rgb8 c) { return std::abs(c.r - c.g) < 20 && std::abs(c.g - c.b) < 20 && c.r > 100; }
std::string str(Rgb8 c) { return fmt::format("({}, {}, {})", c.r, c.g, c.b); }
bool near(Rgb8 a, glm::dvec3 b01, int tol) {
  const Rgb8 b = to_rgb8(b01);
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

// A sphere of radius 10 mm at the origin, valued by z (anterior): dorsal view has anterior at the top.
struct ZSphere {
  TriMesh mesh = support::make_sphere(10.0, {0, 0, 0}, 4);
  std::vector<double> values(double offset) const {
    std::vector<double> v;
    for (const auto& p : mesh.vertices) v.push_back(p.z + offset);
    return v;
  }
};

class DistanceMap : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ensure_display(); }
  ivorybill::testing::ScratchDir dir;
  ZSphere sphere;
  DistanceMapOptions options() const {
    DistanceMapOptions o;
    o.render.width = 400, o.render.height = 300, o.render.view = View::dorsal;
    return o;
  }
  RgbImage render(const std::vector<double>& v, const DistanceMapOptions& o, const std::string& name,
                  DistanceMapResult* r = nullptr) {
    DistanceMapResult result = render_distance_map_png(sphere.mesh, v, o, dir / name);
    if (r) *r = result;
    support::keep_for_viewing(dir / name);
    return read_png(dir / name);
  }
};

// Sphere centre at (200, 150); 10 mm is 0.84 * 150 = 126 px (margin 0.08 each side).
TEST_F(DistanceMap, UnsignedEndsOfTheMapAtTheRightPoles) {
  DistanceMapResult r;
  const RgbImage im = render(sphere.values(10.0), options(), "distance_unsigned.png", &r);
  ASSERT_EQ(im.width, 400);
  ASSERT_EQ(im.height, 300);
  EXPECT_FALSE(r.signed_map);
  EXPECT_GT(r.max_mm, 19.0);  // 99th percentile of 0..20
  EXPECT_LE(r.max_mm, 20.0);
  const Rgb8 top = im.at(200, 150 - 100), bottom = im.at(200, 150 + 100);
  EXPECT_TRUE(yellowish(top)) << str(top);
  EXPECT_TRUE(purplish(bottom)) << str(bottom);
  EXPECT_LT(support::fraction_of(im, to_rgb8(options().render.background)), 0.85);
}

TEST_F(DistanceMap, ColourBarShowsTheMapEnds) {
  const RgbImage im = render(sphere.values(10.0), options(), "distance_bar.png");
  // The bar: 140 px (0.35 * 400) wide ending 20 px from the right, 36..48 px from the bottom.
  const int row = 300 - 42, x0 = 400 - 20 - 140, x1 = 400 - 20;
  EXPECT_TRUE(near(im.at(x0 + 1, row), viridis(0), 3)) << str(im.at(x0 + 1, row));
  EXPECT_TRUE(near(im.at(x1 - 2, row), viridis(1), 8)) << str(im.at(x1 - 2, row));
  EXPECT_TRUE(near(im.at((x0 + x1) / 2, row), viridis(0.5), 6)) << str(im.at((x0 + x1) / 2, row));
  // Tick labels (dark ink) under the bar.
  int ink = 0;
  for (int y = 300 - 31; y < 300 - 14; ++y)
    for (int x = x0; x < x1; ++x) ink += im.at(x, y).r < 90;
  EXPECT_GT(ink, 20) << "no tick labels under the colour bar";
}

TEST_F(DistanceMap, SignedValuesUseTheDivergingMap) {
  DistanceMapResult r;
  DistanceMapOptions o = options();
  o.max_mm = 10;
  const RgbImage im = render(sphere.values(0.0), o, "distance_signed.png", &r);
  EXPECT_TRUE(r.signed_map);
  EXPECT_EQ(r.max_mm, 10);
  const Rgb8 top = im.at(200, 50), bottom = im.at(200, 250), centre = im.at(200, 150);
  EXPECT_TRUE(reddish(top)) << str(top);
  EXPECT_TRUE(bluish(bottom)) << str(bottom);
  EXPECT_TRUE(greyish(centre)) << str(centre);
  const int row = 300 - 42;
  EXPECT_TRUE(near(im.at(241, row), cool_warm(0), 8)) << str(im.at(241, row));
  EXPECT_TRUE(near(im.at(378, row), cool_warm(1), 15)) << str(im.at(378, row));
}

TEST_F(DistanceMap, SameFramingAsThePlainRender) {
  const DistanceMapOptions o = options();
  const RgbImage map = render(sphere.values(10.0), o, "framing_map.png");
  render_meshes_png({{&sphere.mesh, kBoneColour, 1.0, "sphere"}}, o.render, dir / "framing_plain.png");
  const RgbImage plain = read_png(dir / "framing_plain.png");
  const Rgb8 bg = to_rgb8(o.render.background);
  const auto first_non_background = [&](const RgbImage& im, int y) {
    for (int x = 30; x < im.width; ++x)
      if (im.at(x, y) != bg) return x;
    return -1;
  };
  for (int y : {120, 170, 200}) EXPECT_NEAR(first_non_background(map, y), first_non_background(plain, y), 1) << y;
}

TEST_F(DistanceMap, SameRenderTwiceIsIdentical) {
  const RgbImage a = render(sphere.values(10.0), options(), "twice_a.png");
  const RgbImage b = render(sphere.values(10.0), options(), "twice_b.png");
  const ImageDifference d = compare_images(a, b);
  EXPECT_LE(d.max_abs, 2);
  EXPECT_LT(d.fraction_differing, 0.001);
}

TEST_F(DistanceMap, BadInputsAreInvalid) {
  std::vector<double> v = sphere.values(10.0);
  v[7] = std::numeric_limits<double>::quiet_NaN();
  try {
    render_distance_map_png(sphere.mesh, v, options(), dir / "nan.png");
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("vertex 7"));
  }
  v.pop_back();
  try {
    render_distance_map_png(sphere.mesh, v, options(), dir / "short.png");
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(fmt::format("{} distances for {} vertices", v.size(), v.size() + 1)));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "nan.png"));
  EXPECT_THROW(render_distance_map_png(TriMesh{}, {}, options(), dir / "empty.png"), NothingToRenderError);
  DistanceMapOptions o = options();
  o.max_mm = -1;
  EXPECT_THAT(o.validate(), HasSubstr("max_mm"));
  EXPECT_THROW(render_distance_map_png(sphere.mesh, sphere.values(10), o, dir / "neg.png"), ConfigError);
}

TEST_F(DistanceMap, LargeMeshRendersInSeconds) {
  const TriMesh skin = support::make_sphere(30.0, {0, 0, 0}, 7);
  std::vector<double> v;
  for (const auto& p : skin.vertices) v.push_back(std::abs(p.x) * 0.1);
  DistanceMapOptions o;  // 800x600
  o.title = "skin, distance to truth";
  const DistanceMapResult r = render_distance_map_png(skin, v, o, dir / "distance_large.png");
  support::keep_for_viewing(dir / "distance_large.png");
  std::cout << "800x600 distance map of " << skin.triangle_count() << " triangles: " << r.seconds << " s\n";
  EXPECT_LT(r.seconds, 30.0);  // a guard against a hang or an accidental O(n^2), not a benchmark
}

TEST(ColourMaps, FixedEnds) {
  EXPECT_EQ(to_rgb8(viridis(0)), (Rgb8{68, 1, 84}));
  EXPECT_EQ(to_rgb8(viridis(1)), (Rgb8{253, 231, 37}));
  EXPECT_EQ(to_rgb8(cool_warm(0)), (Rgb8{59, 76, 192}));
  EXPECT_EQ(to_rgb8(cool_warm(1)), (Rgb8{180, 4, 38}));
  const Rgb8 mid = to_rgb8(cool_warm(0.5));
  EXPECT_NEAR(mid.r, 221, 3);
  EXPECT_NEAR(mid.g, 221, 3);
  EXPECT_NEAR(mid.b, 221, 3);
}

}  // namespace
}  // namespace ivorybill::qa
