// The rig QA picture: glyph spheres (closed, outward, the right volume), the categorical palette, and a
// render in which the glyphs show where the joints are, sized by their sd, over bones in their colours.
#include "qa/joint_render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "qa/headless_display.h"
#include "qa/png_image.h"
#include "qa_test_support.h"
#include "support/test_support.h"

namespace ivorybill::qa {
namespace {

using namespace ivorybill::qa::testing;

double signed_volume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += glm::dot(m.vertices[t[0]], glm::cross(m.vertices[t[1]], m.vertices[t[2]])) / 6.0;
  return v;
}

TEST(JointRender, SphereGlyphIsClosedOutwardAndOfTheRightVolume) {
  const TriMesh s = sphere_mesh({1.0, 2.0, 3.0}, 2.5, 12);
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : s.triangles)
    for (int e = 0; e < 3; ++e) ++edges[{std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3])}];
  for (const auto& [e, n] : edges) EXPECT_EQ(n, 2) << e.first << "-" << e.second;
  const double exact = 4.0 / 3.0 * 3.14159265358979323846 * 2.5 * 2.5 * 2.5;
  EXPECT_GT(signed_volume(s), 0.95 * exact);  // inscribed polyhedron: a little smaller, positive = outward
  EXPECT_LT(signed_volume(s), exact);
  for (const auto& v : s.vertices) EXPECT_NEAR(glm::length(v - glm::dvec3(1.0, 2.0, 3.0)), 2.5, 1e-12);
}

TEST(JointRender, PaletteHasTenDistinctColoursAndCycles) {
  std::set<std::tuple<double, double, double>> seen;
  for (std::size_t i = 0; i < 10; ++i) {
    const glm::dvec3 c = categorical_colour(i);
    seen.insert({c.r, c.g, c.b});
    EXPECT_EQ(categorical_colour(i + 10), c);
    // No named bone looks like an unnamed (grey) piece: its channels spread by at least 0.2.
    EXPECT_GE(std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}), 0.2) << i;
  }
  EXPECT_EQ(seen.size(), 10u);
}

bool reddish(Rgb8 c) { return c.r > 170 && c.g < 90 && c.b < 90; }

TEST(JointRender, GlyphsSitWhereTheJointsAreAndGrowWithTheirSd) {
  ensure_display();
  ivorybill::testing::ScratchDir dir;
  // Two "bones" along the anterior axis (z), seen from dorsal (+y toward the eye).
  const TriMesh a = make_box({-10, 0, 0}, {3, 3, 20}), b = make_box({10, 0, 0}, {3, 3, 20});
  const std::vector<MeshLayer> bones = {{&a, categorical_colour(1), 1.0, "a"}, {&b, categorical_colour(2), 1.0, "b"}};
  JointRenderOptions o;
  o.render.width = 400, o.render.height = 300;
  auto red_pixels = [&](double sd, const std::string& file, double* mean_x) {
    render_joints_png(bones, {{"joint", {10.0, 0.0, 15.0}, sd, {0.85, 0.1, 0.1}}}, o, dir / file);
    keep_for_viewing(dir / file);
    const RgbImage im = read_png(dir / file);
    int n = 0;
    double sx = 0.0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x)
        if (reddish(im.at(x, y))) ++n, sx += x;
    if (mean_x) *mean_x = n ? sx / n : 0.0;
    return n;
  };
  double x_small = 0, x_large = 0;
  const int small = red_pixels(1.5, "small.png", &x_small);
  const int large = red_pixels(4.0, "large.png", &x_large);
  EXPECT_GT(small, 20);
  // Area grows with the radius squared (labels are dark ink, not red): about (4 / 1.5)^2 = 7.
  EXPECT_GT(large, 4 * small);
  // Dorsal view: the bird's left (+x) is on the picture's left, so the joint at x = +10 mm is left of centre.
  EXPECT_LT(x_large, 0.5 * o.render.width);
  EXPECT_NEAR(x_small, x_large, 3.0);
  EXPECT_THROW(render_joints_png({}, {}, o, dir / "none.png"), NothingToRenderError);
  JointRenderOptions bad = o;
  bad.min_radius_mm = 0.0;
  EXPECT_THROW(render_joints_png(bones, {}, bad, dir / "bad.png"), ConfigError);
}

}  // namespace
}  // namespace ivorybill::qa
