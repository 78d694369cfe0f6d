// Metal detection on a lead sphere (radius 1.6 mm, +3071 HU) in soft tissue with the phantom's radial
// streaks in the slices through it (docs/phantom.md), partial-volume HU from 4³ sub-samples.
#include "volume/metal.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "mask_fixtures.h"
#include "volume/threshold_mask.h"

namespace ivorybill::volume {
namespace {

const glm::dvec3 kCentre(0.3, -0.2, 0.1);
constexpr double kRadius = 1.6;

Volume pellet_scene() {
  Volume v;
  v.geometry = testing::centred_grid({64, 64, 24}, {0.5, 0.5, 0.8});
  const auto& g = v.geometry;
  v.voxels.resize(static_cast<std::size_t>(g.voxel_count()));
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        int hits = 0;
        for (int c = 0; c < 4; ++c)
          for (int b = 0; b < 4; ++b)
            for (int a = 0; a < 4; ++a)
              hits += glm::length(g.index_to_physical(glm::dvec3(i + (a + 0.5) / 4 - 0.5, j + (b + 0.5) / 4 - 0.5,
                                                                 k + (c + 0.5) / 4 - 0.5)) - kCentre) <= kRadius;
        double hu = 60 + (3071 - 60) * hits / 64.0;
        const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
        const double rho = std::hypot(p.x - kCentre.x, p.y - kCentre.y);
        if (std::abs(p.z - kCentre.z) <= kRadius && rho > kRadius && hits == 0)
          hu += 800 * std::cos(6 * std::atan2(p.y - kCentre.y, p.x - kCentre.x)) * std::exp(-(rho - kRadius) / 12);
        v.at(i, j, k) = static_cast<std::int16_t>(std::lround(std::clamp(hu, -1024.0, 3071.0)));
      }
  return v;
}

TEST(Metal, FindsThePelletItsCentreAndVolume) {
  const Volume v = pellet_scene();
  const MetalDetection d = detect_metal(v);
  ASSERT_EQ(d.pieces.size(), 1u);
  const MetalPiece& p = d.pieces[0];
  EXPECT_LT(glm::length(p.centre_mm - kCentre), 0.1);
  const double truth_mm3 = 4.0 / 3.0 * M_PI * kRadius * kRadius * kRadius;  // 17.2 mm³
  EXPECT_NEAR(p.volume_mm3, truth_mm3, 0.3 * truth_mm3);
  EXPECT_EQ(p.max_hu, 3071);
  EXPECT_EQ(d.to_json()["pieces"][0]["voxels"], p.voxels);
}

TEST(Metal, BoneAndSkinDecisionsIgnoreThePelletAndItsStreaks) {
  const Volume v = pellet_scene();
  const MetalDetection d = detect_metal(v);
  // Bone threshold midway between tissue and bone: the pellet and bright streaks exceed it.
  LabelMap bone = threshold_mask(v, 530);
  ASSERT_GT(testing::count_nonzero(bone), 100);
  EXPECT_GT(rethreshold_across_region(bone, v, 530, d.region), 0);
  EXPECT_EQ(testing::count_nonzero(bone), 0);
  // Skin threshold: dark streaks fall below it near the pellet; the interpolated slices are all tissue.
  LabelMap skin = threshold_mask(v, -470);
  const std::int64_t holes = static_cast<std::int64_t>(skin.voxels.size()) - testing::count_nonzero(skin);
  ASSERT_GT(holes, 0);
  rethreshold_across_region(skin, v, -470, d.region);
  EXPECT_EQ(testing::count_nonzero(skin), static_cast<std::int64_t>(skin.voxels.size()));
}

TEST(Metal, NoMetalGivesAnEmptyRegionAndBadOptionsAreErrors) {
  const Volume v = testing::blurred_spheres(8, 4, 0.5);
  const MetalDetection d = detect_metal(v);
  EXPECT_TRUE(d.pieces.empty());
  EXPECT_EQ(d.region_voxels, 0);
  LabelMap bone = threshold_mask(v, 530);
  EXPECT_EQ(rethreshold_across_region(bone, v, 530, d.region), 0);
  MetalOptions o;
  o.metal_hu = 900;  // below bone
  EXPECT_THROW(detect_metal(v, o), ConfigError);
  o = {};
  o.streak_radius_mm = -1;
  EXPECT_THROW(detect_metal(v, o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::volume
