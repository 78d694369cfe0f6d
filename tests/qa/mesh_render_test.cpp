#include "qa/mesh_render.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <iostream>

#include "qa/headless_display.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::qa {
namespace {

using namespace ivorybill::qa::testing;

// Skin: unit sphere. Bone: an elongated box inside it, long along anterior (z), narrow dorsally (y),
// so dorsal (looking along y) and lateral (along x) views show different bone outlines.
struct Specimen {
  TriMesh skin = make_sphere(1.0, {0, 0, 0}, 4);
  TriMesh bone = make_box({0, 0, 0}, {0.35, 0.15, 0.7});
  std::vector<MeshLayer> layers() const {
    return {{&bone, kBoneColour, 1.0, "skeleton"}, {&skin, kSkinColour, kSkinOpacity, "skin"}};
  }
};

bool pinkish(Rgb8 c) { return c.r > c.g + 25 && c.r > c.b + 25; }
double fraction_if(const RgbImage& im, bool (*pred)(Rgb8)) {
  std::size_t n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) n += pred(im.at(x, y));
  return static_cast<double>(n) / (double(im.width) * im.height);
}

RgbImage render(const std::vector<MeshLayer>& layers, const RenderOptions& o, const std::filesystem::path& png,
                double* seconds = nullptr) {
  MeshRenderResult r = render_meshes_png(layers, o, png);
  if (seconds) *seconds = r.seconds;
  keep_for_viewing(png);
  return read_png(png);
}

class MeshRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ensure_display(); }  // works under plain ctest with no DISPLAY
  ivorybill::testing::ScratchDir dir;
  Specimen specimen;
};

TEST_F(MeshRender, DorsalRenderHasSizeBackgroundAndSkin) {
  RenderOptions o;
  o.width = 640, o.height = 480, o.view = View::dorsal;
  double seconds = 0;
  RgbImage im = render(specimen.layers(), o, dir / "render_dorsal.png", &seconds);
  std::cout << "dorsal 640x480 render: " << seconds << " s\n";
  ASSERT_EQ(im.width, 640);
  ASSERT_EQ(im.height, 480);
  const double background = fraction_of(im, to_rgb8(o.background));
  EXPECT_GT(background, 0.3);   // not filled by the mesh
  EXPECT_LT(background, 0.85);  // not blank: the sphere covers about a third
  EXPECT_GT(fraction_if(im, pinkish), 0.05) << "translucent skin colour missing";
  // The centre sees bone through skin: brighter and less pink than skin over background.
  Rgb8 centre = im.at(320, 240), skin_only = im.at(320 - 150, 240);
  EXPECT_TRUE(pinkish(skin_only)) << int(skin_only.r) << "," << int(skin_only.g) << "," << int(skin_only.b);
  EXPECT_NE(centre, skin_only);
}

TEST_F(MeshRender, DorsalAndLateralDiffer) {
  RenderOptions o;
  o.width = 400, o.height = 300;
  o.view = View::dorsal;
  RgbImage dorsal = render(specimen.layers(), o, dir / "render_a.png");
  o.view = View::left_lateral;
  RgbImage lateral = render(specimen.layers(), o, dir / "render_left_lateral.png");
  ImageDifference d = compare(dorsal, lateral);
  EXPECT_GT(d.fraction_differing, 0.02);
}

TEST_F(MeshRender, SameRenderTwiceIsIdentical) {
  RenderOptions o;
  o.width = 400, o.height = 300;
  o.view = View::left_lateral;
  RgbImage a = render(specimen.layers(), o, dir / "twice_a.png");
  RgbImage b = render(specimen.layers(), o, dir / "twice_b.png");
  ImageDifference d = compare(a, b);
  EXPECT_LE(d.max, 2);
  EXPECT_LT(d.fraction_differing, 0.001);
}

TEST_F(MeshRender, AllSixViewsRender) {
  for (View v :
       {View::dorsal, View::ventral, View::left_lateral, View::right_lateral, View::anterior, View::posterior}) {
    RenderOptions o;
    o.width = 200, o.height = 160, o.view = v;
    RgbImage im = render(specimen.layers(), o, dir / "view.png");
    EXPECT_LT(fraction_of(im, to_rgb8(o.background)), 0.95) << view_name(v);
  }
}

TEST_F(MeshRender, EmptyLayerIsSkippedAndNamed) {
  TriMesh empty;
  RenderOptions o;
  o.width = 320, o.height = 240;
  std::vector<MeshLayer> layers = {{&specimen.bone, kBoneColour, 1.0, "skeleton"},
                                   {&empty, kSkinColour, kSkinOpacity, "skin"}};
  MeshRenderResult r = render_meshes_png(layers, o, dir / "skin_empty.png");
  keep_for_viewing(dir / "skin_empty.png");
  ASSERT_EQ(r.skipped_layers.size(), 1u);
  EXPECT_EQ(r.skipped_layers[0], "skin");
  EXPECT_EQ(r.triangles_drawn, specimen.bone.triangle_count());
}

TEST_F(MeshRender, AllEmptyThrowsNothingToRender) {
  TriMesh empty;
  std::vector<MeshLayer> layers = {{&empty, kSkinColour, kSkinOpacity, "skin"},
                                   {nullptr, kBoneColour, 1.0, "skeleton"}};
  try {
    render_meshes_png(layers, RenderOptions{}, dir / "nothing.png");
    FAIL();
  } catch (const NothingToRenderError& e) {
    EXPECT_THAT(e.what(), HasSubstr("skin, skeleton"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "nothing.png"));
}

TEST_F(MeshRender, BadTriangleIndexIsInvalidInput) {
  TriMesh bad = specimen.bone;
  bad.triangles[3][1] = 99;
  EXPECT_THROW(render_meshes_png({{&bad, kBoneColour, 1.0, "bone"}}, RenderOptions{}, dir / "bad.png"),
               InvalidInputError);
}

// About a third of a thesis-size skin (327 k triangles) over a box: prints the time for the record.
TEST_F(MeshRender, LargeMeshRendersInSeconds) {
  TriMesh skin = make_sphere(30.0, {0, 0, 0}, 7);
  TriMesh bone = make_box({0, 0, 0}, {10, 5, 20});
  RenderOptions o;  // 800x600
  MeshRenderResult r = render_meshes_png(
      {{&bone, kBoneColour, 1.0, "skeleton"}, {&skin, kSkinColour, kSkinOpacity, "skin"}}, o, dir / "large.png");
  keep_for_viewing(dir / "large.png");
  std::cout << "800x600 render of " << r.triangles_drawn << " triangles: " << r.seconds << " s\n";
  EXPECT_EQ(r.triangles_drawn, skin.triangle_count() + bone.triangle_count());
  EXPECT_LT(r.seconds, 30.0);  // a guard against a hang or an accidental O(n^2), not a benchmark
}

TEST(RenderOptions, Validate) {
  EXPECT_EQ(RenderOptions{}.validate(), "");
  RenderOptions o;
  o.left = {-1, 0, 0};
  EXPECT_THAT(o.validate(), HasSubstr("mirrored"));
  o = {};
  o.dorsal = {0, 2, 0};
  EXPECT_THAT(o.validate(), HasSubstr("unit vector"));
  o = {};
  o.width = 10;
  EXPECT_THAT(o.validate(), HasSubstr("size"));
}

}  // namespace
}  // namespace ivorybill::qa
