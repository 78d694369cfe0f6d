#include "qa/viewer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "qa/mesh_render.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;
using ::testing::Not;

namespace ivorybill::qa {
namespace {

using namespace ivorybill::qa::testing;

// A 0 HU box with a 1000 HU ball of radius 3 mm at `blob` (mm LPS), on a grid whose voxel axes are
// permuted and flipped against LPS and whose origin is far from 0: slices only land under the mesh when the
// viewer uses the direction and origin.
Volume oblique_volume(glm::dvec3 blob) {
  Volume v;
  v.geometry.dims = {30, 40, 21};
  v.geometry.spacing = {1.0, 0.8, 1.5};
  // i -> -y (anterior), j -> +x (left), k -> +z (superior): right-handed, not the identity.
  v.geometry.direction = glm::dmat3(glm::dvec3(0, -1, 0), glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 1));
  v.geometry.origin = {100, 50, -20};
  v.voxels.assign(static_cast<std::size_t>(v.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < v.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < v.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < v.geometry.dims[0]; ++i)
        if (glm::length(v.geometry.index_to_physical({double(i), double(j), double(k)}) - blob) < 3.0)
          v.at(i, j, k) = 1000;
  return v;
}

struct Centroid {
  double x = 0, y = 0;
  std::size_t n = 0;
};
// Above the legend line (bottom 40 rows), whose white text would count as white.
Centroid centroid_of(const RgbImage& im, bool (*pred)(Rgb8)) {
  Centroid c;
  for (int y = 0; y < im.height - 40; ++y)
    for (int x = 0; x < im.width; ++x)
      if (pred(im.at(x, y))) c.x += x, c.y += y, ++c.n;
  if (c.n) c.x /= c.n, c.y /= c.n;
  return c;
}
bool white(Rgb8 c) { return c.r >= 250 && c.g >= 250 && c.b >= 250; }
bool grey(Rgb8 c) { return c.r == c.g && c.g == c.b && c.r > 30 && c.r < 230; }
bool bluish(Rgb8 c) { return c.b > c.r + 40 && c.b > 90; }  // the first "other" mesh colour

TEST(ViewerStyles, SkinTranslucentBoneIvoryOthersDistinct) {
  TriMesh m;
  Volume v;
  std::vector<ViewerLayer> layers = {{"ct.nrrd", &v, nullptr},          {"skin.vtp", nullptr, &m},
                                     {"skeleton.vtp", nullptr, &m},     {"Skin_old.stl", nullptr, &m},
                                     {"humerus_bone.ply", nullptr, &m}, {"pellet.obj", nullptr, &m}};
  auto s = assign_mesh_styles(layers);
  ASSERT_EQ(s.size(), layers.size());
  EXPECT_EQ(s[1].rgb, kSkinColour);
  EXPECT_LT(s[1].opacity, 1.0);
  EXPECT_EQ(s[2].rgb, kBoneColour);
  EXPECT_EQ(s[4].rgb, kBoneColour);
  EXPECT_EQ(s[3].opacity, 1.0);  // only the first skin is translucent
  EXPECT_NE(s[3].rgb, kSkinColour);
  EXPECT_NE(s[3].rgb, s[5].rgb);
  EXPECT_NE(s[5].rgb, kBoneColour);
}

TEST(ViewerPlanes, MatchVoxelAxesToAnatomicalPlanes) {
  ImageGeometry g;
  g.dims = {11, 21, 31};
  auto p = centre_slice_planes(g);
  EXPECT_EQ(p[0].kind, SlicePlaneKind::axial);
  EXPECT_EQ(p[0].axis, 2);
  EXPECT_EQ(p[0].index, 15);
  EXPECT_EQ(p[1].axis, 1);
  EXPECT_EQ(p[2].axis, 0);
  EXPECT_NEAR(glm::length(p[0].centre - glm::dvec3(5, 10, 15)), 0.0, 1e-12);

  Volume v = oblique_volume({0, 0, 0});
  p = centre_slice_planes(v.geometry);
  EXPECT_EQ(p[0].axis, 2);  // k is superior
  EXPECT_EQ(p[1].axis, 0);  // i is anterior (-P): coronal
  EXPECT_EQ(p[2].axis, 1);  // j is left: sagittal
  EXPECT_NEAR(glm::length(p[1].normal - glm::dvec3(0, -1, 0)), 0.0, 1e-12);
  EXPECT_NEAR(glm::length(p[0].centre - v.geometry.index_to_physical({14.5, 19.5, 10})), 0.0, 1e-9);
  EXPECT_THROW(centre_slice_planes(ImageGeometry{}), InvalidInputError);
}

// Slices and surfaces must share one physical frame: a mesh placed at a blob's position covers it in the slice.
TEST(Viewer, SlicesAndSurfacesShareThePhysicalFrame) {
  ivorybill::testing::ScratchDir dir;
  // In the axial plane through the centre (k = 10, z = -20 + 15 = -5 mm), well away from the volume's centre.
  const glm::dvec3 grid_centre = oblique_volume({0, 0, 0}).geometry.index_to_physical({14.5, 19.5, 10});
  const glm::dvec3 blob = grid_centre + glm::dvec3(9.0, 6.0, 0.0);
  Volume v = oblique_volume(blob);
  TriMesh sphere = make_sphere(3.0, blob, 3);
  ViewerOptions o;
  o.offscreen = true;
  o.width = 400, o.height = 400;
  o.camera = ViewerCamera::superior;
  Viewer viewer({{"ct", &v, nullptr}, {"marker", nullptr, &sphere}}, o);

  viewer.toggle_layer(1);  // slices only
  viewer.screenshot(dir / "slices.png");
  RgbImage slices = read_png(dir / "slices.png");
  viewer.toggle_layer(0);
  viewer.toggle_layer(1);  // mesh only, same camera
  viewer.screenshot(dir / "mesh.png");
  RgbImage mesh = read_png(dir / "mesh.png");
  viewer.toggle_layer(0);
  viewer.screenshot(dir / "both.png");
  keep_for_viewing(dir / "both.png");

  Centroid b = centroid_of(slices, white), m = centroid_of(mesh, bluish);
  ASSERT_GT(b.n, 50u);
  ASSERT_GT(m.n, 50u);
  EXPECT_NEAR(b.x, m.x, 2.0);
  EXPECT_NEAR(b.y, m.y, 2.0);
  // Off the image centre, so a viewer ignoring the direction would have put the blob elsewhere.
  EXPECT_GT(std::hypot(b.x - 200, b.y - 200), 30.0);
  // Seen from above the head with anterior up, the patient's left (+x) is on the screen's left (the
  // opposite of the radiological convention, which looks from the feet): the blob is 9 mm to the left.
  Centroid g = centroid_of(slices, grey);
  EXPECT_LT(b.x, g.x - 10);
  // Anterior is -y and the blob is +6 mm in y (posterior), so below the centre.
  EXPECT_GT(b.y, g.y + 5);
}

TEST(Viewer, KeysToggleLayersWindowPlanesAndScreenshots) {
  ivorybill::testing::ScratchDir dir;
  Volume v = oblique_volume({100, 50, -5});
  TriMesh sphere = make_sphere(3.0, {100, 50, -5}, 2), empty;
  std::string printed;
  ViewerOptions o;
  o.offscreen = true;
  o.width = 200, o.height = 160;
  o.screenshot_prefix = dir / "view_";
  o.print = [&](const std::string& s) { printed += s; };
  Viewer viewer({{"ct.nrrd", &v, nullptr}, {"skin.vtp", nullptr, &sphere}, {"none.stl", nullptr, &empty}}, o);

  EXPECT_THAT(viewer.legend(), HasSubstr("1:ct.nrrd [on]"));
  EXPECT_THAT(viewer.legend(), HasSubstr("3:none.stl [empty]"));
  EXPECT_THAT(viewer.legend(), HasSubstr("WL 40/1000"));
  EXPECT_TRUE(viewer.handle_key("2"));
  EXPECT_FALSE(viewer.layer_visible(1));
  EXPECT_THAT(viewer.legend(), HasSubstr("2:skin.vtp [off]"));
  EXPECT_TRUE(viewer.handle_key("2"));
  EXPECT_TRUE(viewer.layer_visible(1));
  EXPECT_FALSE(viewer.layer_visible(2));  // empty: never drawn
  EXPECT_TRUE(viewer.handle_key("9"));    // no layer 9: harmless

  const std::int64_t k0 = viewer.slice_planes(0)[0].index;
  EXPECT_TRUE(viewer.handle_key("Up"));
  EXPECT_EQ(viewer.slice_planes(0)[0].index, k0 + 1);
  EXPECT_TRUE(viewer.handle_key("Next"));
  EXPECT_EQ(viewer.slice_planes(0)[0].index, k0 - 9);
  for (int i = 0; i < 5; ++i) viewer.handle_key("Next");
  EXPECT_EQ(viewer.slice_planes(0)[0].index, 0);  // clamped
  EXPECT_TRUE(viewer.handle_key("Tab"));
  EXPECT_THAT(viewer.legend(), HasSubstr("coronal plane"));
  EXPECT_TRUE(viewer.handle_key("Down"));
  EXPECT_EQ(viewer.slice_planes(0)[1].index, (30 - 1) / 2 - 1);
  EXPECT_THROW(viewer.slice_planes(1), InvalidInputError);

  viewer.set_window(300, 0.5);
  EXPECT_EQ(viewer.window_level(), 300);
  EXPECT_EQ(viewer.window_width(), 1);  // clamped

  EXPECT_TRUE(viewer.handle_key("w"));
  EXPECT_TRUE(viewer.handle_key("s"));
  EXPECT_TRUE(viewer.handle_key("r"));
  EXPECT_TRUE(viewer.handle_key("h"));
  EXPECT_THAT(printed, HasSubstr("right drag window/level"));
  EXPECT_TRUE(viewer.handle_key("p"));
  EXPECT_TRUE(viewer.handle_key("p"));
  EXPECT_TRUE(std::filesystem::exists(dir / "view_000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "view_001.png"));
  EXPECT_THAT(printed, HasSubstr("view_001.png"));
  RgbImage shot = read_png(dir / "view_001.png");
  EXPECT_EQ(shot.width, 200);
  EXPECT_EQ(shot.height, 160);
  EXPECT_FALSE(viewer.handle_key("F12"));
}

TEST(Viewer, DefaultViewShowsGreySlicesAndTranslucentSkin) {
  ivorybill::testing::ScratchDir dir;
  Volume v = oblique_volume({100, 50, -5});
  TriMesh skin = make_sphere(8.0, v.geometry.index_to_physical({14.5, 19.5, 10}), 3);
  ViewerOptions o;
  o.offscreen = true;
  o.width = 480, o.height = 360;
  Viewer viewer({{"ct.nrrd", &v, nullptr}, {"skin.vtp", nullptr, &skin}}, o);
  viewer.screenshot(dir / "default.png");
  keep_for_viewing(dir / "default.png");
  RgbImage im = read_png(dir / "default.png");
  std::size_t grey_px = 0, pink_px = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      Rgb8 c = im.at(x, y);
      grey_px += grey(c);
      pink_px += c.r > c.b + 30 && c.r > c.g + 15;
    }
  EXPECT_GT(grey_px, im.width * im.height / 20);
  EXPECT_GT(pink_px, 200u);
}

TEST(Viewer, RejectsBadLayersAndOptions) {
  TriMesh m;
  Volume v;
  ViewerOptions o;
  o.offscreen = true;
  EXPECT_THROW(Viewer({{"nothing", nullptr, nullptr}}, o), InvalidInputError);
  EXPECT_THROW(Viewer({{"both", &v, &m}}, o), InvalidInputError);
  o.window_width = 0;
  EXPECT_THROW(Viewer({}, o), ConfigError);
  EXPECT_EQ(parse_viewer_camera("Superior"), ViewerCamera::superior);
  EXPECT_THROW(parse_viewer_camera("top"), ConfigError);
  // An empty volume is listed, not drawn.
  o.window_width = 1000;
  Viewer viewer({{"void.nrrd", &v, nullptr}}, o);
  EXPECT_THAT(viewer.legend(), HasSubstr("void.nrrd [empty]"));
}

}  // namespace
}  // namespace ivorybill::qa
