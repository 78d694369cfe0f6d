// Golden-image tests: fixed scenes built in code are rendered and compared with the baselines in
// tests/qa/golden/<name>.png under a tolerance (qa/golden_image.h), as VTK's regression images are. Renders
// run headless under the private Xvfb that ensure_display() starts (Mesa llvmpipe).
//
// Tolerance: a pixel differs when a channel moves by more than 16 levels; a test fails when more than
// 0.5 % of the pixels differ, or when the size changed. On failure the rendered picture and the yellow-scale
// difference are written to $IVORYBILL_GOLDEN_OUT (default: <temp dir>/ivorybill_golden) and named in the
// message.
//
// Regenerate after an intended change of the pictures (then look at them and commit them):
//   IVORYBILL_UPDATE_GOLDEN=1 ./tests/ivorybill_qa_tests --gtest_filter='Golden*'
// A missing baseline is a failure that says this. What each baseline shows: tests/qa/golden/README.md.
#include "qa/golden_image.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <numbers>

#include "qa/distance_map.h"
#include "qa/headless_display.h"
#include "qa/histogram_plot.h"
#include "qa/mesh_render.h"
#include "qa/png_image.h"
#include "qa/slice_overlay.h"
#include "qa_test_support.h"
#include "support/test_support.h"

using ::testing::HasSubstr;

namespace ivorybill::qa {
namespace {

using namespace ivorybill::qa::testing;
namespace fs = std::filesystem;

constexpr int kWidth = 320, kHeight = 240;

fs::path golden_dir() { return ivorybill::testing::source_dir() / "tests" / "qa" / "golden"; }

fs::path failure_dir() {
  const char* out = std::getenv("IVORYBILL_GOLDEN_OUT");
  return out && *out ? fs::path(out) : fs::temp_directory_path() / "ivorybill_golden";
}

GoldenOptions golden_options() {
  GoldenOptions o;  // 16 levels, 0.5 %
  o.failure_dir = failure_dir();
  o.update = golden_update_requested();
  return o;
}

// Compares `rendered` with golden/<name>.png and prints the numbers (the run-to-run record).
void expect_golden(const fs::path& rendered, const std::string& name) {
  keep_for_viewing(rendered);
  const GoldenComparison c = compare_with_golden(rendered, golden_dir() / (name + ".png"), golden_options());
  std::cout << "golden " << name << ": " << c.message << "\n";
  EXPECT_TRUE(c.passed()) << c.message;
}

// Closed cylinder from `base` along the unit vector `axis`, CCW from outside.
TriMesh make_cylinder(glm::dvec3 base, glm::dvec3 axis, double radius, double length, int segments = 32) {
  const glm::dvec3 helper = std::abs(axis.x) < 0.9 ? glm::dvec3{1, 0, 0} : glm::dvec3{0, 1, 0};
  const glm::dvec3 u = glm::normalize(glm::cross(axis, helper)), v = glm::cross(axis, u);
  TriMesh m;
  for (int ring = 0; ring < 2; ++ring)
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * std::numbers::pi * i / segments;
      m.vertices.push_back(base + axis * (ring * length) + radius * (std::cos(a) * u + std::sin(a) * v));
    }
  const int bottom = static_cast<int>(m.vertices.size()), top = bottom + 1;
  m.vertices.push_back(base);
  m.vertices.push_back(base + axis * length);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    // (u, v, axis) is right-handed, so increasing angle runs CCW seen from the top (+axis).
    m.triangles.push_back({i, j, segments + j});
    m.triangles.push_back({i, segments + j, segments + i});
    m.triangles.push_back({bottom, j, i});
    m.triangles.push_back({top, segments + i, segments + j});
  }
  return m;
}

// A stand-in specimen, mm LPS (anterior +z, left +x, dorsal +y): an icosphere "skin" of radius 20 over a
// "skeleton" of a box trunk and a cylinder neck running anterior, shifted left and dorsal so that the
// dorsal and left-lateral views show different outlines.
struct Specimen {
  TriMesh skin = make_sphere(20.0, {0, 0, 0}, 4);
  TriMesh trunk = make_box({0, -3, -4}, {8, 5, 9});
  TriMesh neck = make_cylinder({3, 2, 4}, {0, 0, 1}, 3.0, 13.0);
  std::vector<MeshLayer> layers() const {
    return {{&trunk, kBoneColour, 1.0, "trunk"},
            {&neck, kBoneColour, 1.0, "neck"},
            {&skin, kSkinColour, kSkinOpacity, "skin"}};
  }
};

class Golden : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ensure_display(); }
  ivorybill::testing::ScratchDir dir;
};

TEST_F(Golden, SpecimenDorsal) {
  Specimen s;
  RenderOptions o;
  o.width = kWidth, o.height = kHeight, o.view = View::dorsal;
  render_meshes_png(s.layers(), o, dir / "specimen_dorsal.png");
  expect_golden(dir / "specimen_dorsal.png", "specimen_dorsal");
}

TEST_F(Golden, SpecimenLeftLateral) {
  Specimen s;
  RenderOptions o;
  o.width = kWidth, o.height = kHeight, o.view = View::left_lateral;
  render_meshes_png(s.layers(), o, dir / "specimen_left_lateral.png");
  expect_golden(dir / "specimen_left_lateral.png", "specimen_left_lateral");
}

// Distance of a radius-20 sphere to a radius-18 sphere shifted 2 mm anterior: 0 at the anterior pole,
// rising to 4 mm at the posterior one; on a fixed 0..4 mm scale, seen from the left.
TEST_F(Golden, DistanceMapSphere) {
  const TriMesh sphere = make_sphere(20.0, {0, 0, 0}, 4);
  const glm::dvec3 other_centre{0, 0, 2};
  std::vector<double> d;
  for (const glm::dvec3& v : sphere.vertices) d.push_back(std::abs(glm::length(v - other_centre) - 18.0));
  DistanceMapOptions o;
  o.render.width = kWidth, o.render.height = kHeight, o.render.view = View::left_lateral;
  o.max_mm = 4.0;
  render_distance_map_png(sphere, d, o, dir / "distance_map_sphere.png");
  expect_golden(dir / "distance_map_sphere.png", "distance_map_sphere");
}

// A 40x30 synthetic slice (0.5 mm pixels): dark background, a soft-tissue ellipse with a bright bone disc
// inside and a left-to-right ramp; the skin mask is the ellipse, the bone mask the disc. Drawn 320x240.
TEST_F(Golden, SliceOverlayTwoMasks) {
  constexpr int w = 40, h = 30;
  GraySlice slice{w, h, 0.5, 0.5, std::vector<std::uint8_t>(w * h, 0)};
  std::vector<std::uint8_t> skin(w * h, 0), bone(w * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double ex = (x + 0.5 - 20) / 15, ey = (y + 0.5 - 15) / 10;
      const double bx = x + 0.5 - 23, by = y + 0.5 - 14;
      const bool in_skin = ex * ex + ey * ey <= 1, in_bone = bx * bx + by * by <= 25;
      std::uint8_t value = static_cast<std::uint8_t>(20 + x);
      if (in_skin) value = static_cast<std::uint8_t>(110 + x);
      if (in_bone) value = 230;
      slice.pixels[y * w + x] = value;
      skin[y * w + x] = in_skin, bone[y * w + x] = in_bone;
    }
  SliceOverlayOptions o;
  o.min_long_side_px = kWidth;
  write_slice_overlay_png(slice,
                          {{skin, {0.85, 0.25, 0.45}, "skin"}, {bone, {0.1, 0.55, 0.8}, "bone"}},
                          dir / "slice_overlay_two_masks.png", "slice 12 of 30, window L 400 W 2000", o);
  expect_golden(dir / "slice_overlay_two_masks.png", "slice_overlay_two_masks");
}

// Air peak at -1000, soft tissue at 40, bone at 1200 HU in 10 HU bins; window L 400 W 2000, thresholds
// skin -400 and bone 300 HU, nominal tissue marks.
TEST_F(Golden, HistogramWindowThresholds) {
  HistogramSeries hist{-1100, 10, std::vector<std::int64_t>(310, 0)};
  auto peak = [&](double hu, double sigma, double n) {
    for (std::size_t b = 0; b < hist.counts.size(); ++b) {
      const double x = hist.first_hu + (b + 0.5) * hist.bin_width_hu;
      hist.counts[b] += static_cast<std::int64_t>(n * std::exp(-0.5 * (x - hu) * (x - hu) / (sigma * sigma)));
    }
  };
  peak(-1000, 20, 1e6);
  peak(40, 40, 1e5);
  peak(1200, 150, 1e4);
  HistogramMarks marks;
  marks.window = HuWindow{400, 2000};
  marks.thresholds = {{-400, "skin", {0.85, 0.25, 0.45}}, {300, "bone", {0.1, 0.55, 0.8}}};
  HistogramPlotOptions o;
  o.width = 480, o.height = 200, o.title = "HU histogram";
  write_histogram_png(hist, marks, dir / "histogram_window_thresholds.png", o);
  expect_golden(dir / "histogram_window_thresholds.png", "histogram_window_thresholds");
}

// The comparison itself, on pictures made in code (no baselines involved).
class GoldenImage : public ::testing::Test {
 protected:
  ivorybill::testing::ScratchDir dir;
  RgbImage base{100, 50, Rgb8{40, 80, 120}};
  GoldenOptions options() const {
    GoldenOptions o;
    o.failure_dir = dir / "failures";
    return o;
  }
};

TEST_F(GoldenImage, SmallChangesWithinToleranceMatch) {
  RgbImage now = base;
  for (int x = 0; x < 100; ++x) now.set(x, 10, Rgb8{56, 80, 120});  // +16 levels: within tolerance
  for (int x = 0; x < 20; ++x) now.set(x, 20, Rgb8{255, 255, 255});  // 20 of 5000 pixels = 0.4 %
  write_png(base, dir / "base.png");
  write_png(now, dir / "now.png");
  const GoldenComparison c = compare_with_golden(dir / "now.png", dir / "base.png", options());
  EXPECT_EQ(c.outcome, GoldenOutcome::matched) << c.message;
  EXPECT_NEAR(c.difference.fraction_differing, 0.004, 1e-12);
  EXPECT_TRUE(c.rendered_copy.empty());
}

TEST_F(GoldenImage, TooManyDifferingPixelsFailAndLeaveTheDifferencePicture) {
  RgbImage now = base;
  for (int x = 0; x < 30; ++x) now.set(x, 20, Rgb8{255, 255, 255});  // 0.6 %
  write_png(base, dir / "base.png");
  write_png(now, dir / "now.png");
  const GoldenComparison c = compare_with_golden(dir / "now.png", dir / "base.png", options());
  EXPECT_EQ(c.outcome, GoldenOutcome::differs);
  EXPECT_FALSE(c.passed());
  EXPECT_NEAR(c.difference.fraction_differing, 0.006, 1e-12);
  EXPECT_THAT(c.message, HasSubstr((dir / "base.png").string()));
  EXPECT_THAT(c.message, HasSubstr("0.6000 %"));
  EXPECT_THAT(c.message, HasSubstr(c.difference_png.string()));
  EXPECT_THAT(c.message, HasSubstr(c.rendered_copy.string()));
  ASSERT_TRUE(fs::exists(c.rendered_copy));
  const RgbImage diff = read_png(c.difference_png);
  EXPECT_EQ(diff.at(50, 20), (Rgb8{0, 0, 0}));  // unchanged: black
  EXPECT_NE(diff.at(5, 20), (Rgb8{0, 0, 0}));   // changed: on the yellow scale
}

TEST_F(GoldenImage, SizeMismatchFailsNamingBothSizes) {
  write_png(base, dir / "base.png");
  write_png(RgbImage(101, 50, Rgb8{40, 80, 120}), dir / "now.png");
  const GoldenComparison c = compare_with_golden(dir / "now.png", dir / "base.png", options());
  EXPECT_EQ(c.outcome, GoldenOutcome::size_mismatch);
  EXPECT_THAT(c.message, HasSubstr("101x50"));
  EXPECT_THAT(c.message, HasSubstr("100x50"));
}

TEST_F(GoldenImage, MissingBaselineFailsSayingHowToCreateIt) {
  write_png(base, dir / "now.png");
  const GoldenComparison c = compare_with_golden(dir / "now.png", dir / "none.png", options());
  EXPECT_EQ(c.outcome, GoldenOutcome::missing_baseline);
  EXPECT_FALSE(c.passed());
  EXPECT_THAT(c.message, HasSubstr("IVORYBILL_UPDATE_GOLDEN=1"));
  EXPECT_TRUE(fs::exists(c.rendered_copy));
}

TEST_F(GoldenImage, UpdateWritesTheBaselineAndPasses) {
  write_png(base, dir / "now.png");
  GoldenOptions o = options();
  o.update = true;
  const GoldenComparison c = compare_with_golden(dir / "now.png", dir / "golden" / "new.png", o);
  EXPECT_EQ(c.outcome, GoldenOutcome::baseline_written);
  EXPECT_TRUE(c.passed());
  EXPECT_EQ(read_png(dir / "golden" / "new.png").rgb, base.rgb);
}

TEST_F(GoldenImage, BadTolerancesAreConfigErrors) {
  write_png(base, dir / "now.png");
  GoldenOptions o = options();
  o.channel_tolerance = 300;
  EXPECT_THROW(compare_with_golden(dir / "now.png", dir / "now.png", o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::qa
