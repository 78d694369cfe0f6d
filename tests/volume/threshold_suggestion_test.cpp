#include "volume/threshold_suggestion.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/volume_reader.h"
#include "support/test_support.h"
#include "volume/connected_components.h"
#include "volume/fill_holes.h"
#include "volume/mask_fixtures.h"
#include "volume/threshold_mask.h"

namespace ivorybill::volume {
namespace {

using volume::testing::blurred_spheres;
using volume::testing::count_nonzero;

double sphere_mm3(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

// Soft tissue +60 in air −1000: the half-maximum threshold is (−1000 + 60) / 2 = −470, and the mask at
// that threshold recovers the sphere's volume.
TEST(ThresholdSuggestion, BlurredSphereGivesMidpointAndRecoversVolume) {
  const Volume v = blurred_spheres(10, 0, 0.6);
  const ThresholdSuggestion s = suggest_thresholds(v);
  EXPECT_NEAR(s.air_peak_hu, -1000, 5);
  EXPECT_NEAR(s.tissue_peak_hu, 60, 5);
  EXPECT_NEAR(s.air_tissue_hu, -470, 5);
  const LabelMap m = threshold_mask(v, s.air_tissue_hu);
  const double mm3 = count_nonzero(m) * v.geometry.voxel_volume_mm3();
  EXPECT_NEAR(mm3 / sphere_mm3(10), 1.0, 0.02) << mm3;
  // No bone in this volume: the nominal +1000 HU (thesis ch. 4) stands in, and the method says so.
  EXPECT_NE(s.method.find("nominal"), std::string::npos) << s.method;
  EXPECT_DOUBLE_EQ(s.tissue_bone_hu, 0.5 * (s.tissue_peak_hu + 1000));
}

TEST(ThresholdSuggestion, NoisyTissueWithBoneCore) {
  const Volume v = blurred_spheres(12, 5, 0.6, 20);
  const ThresholdSuggestion s = suggest_thresholds(v);
  EXPECT_NEAR(s.air_tissue_hu, -470, 15);
  EXPECT_NEAR(s.tissue_peak_hu, 60, 10);
  EXPECT_NEAR(s.bone_level_hu, 1000, 60);
  EXPECT_NEAR(s.tissue_bone_hu, 530, 40);
  EXPECT_NE(s.method.find("percentile"), std::string::npos);
  LabelMap bone = threshold_mask(v, s.tissue_bone_hu);
  remove_small_components(bone, 1.0);  // noise specks
  const double mm3 = count_nonzero(bone) * v.geometry.voxel_volume_mm3();
  EXPECT_NEAR(mm3 / sphere_mm3(5), 1.0, 0.06) << mm3;
  const nlohmann::json j = s.to_json();
  for (const char* key : {"air_tissue_hu", "tissue_bone_hu", "air_peak_hu", "tissue_peak_hu", "bone_level_hu", "method"})
    EXPECT_TRUE(j.contains(key)) << key;
}

TEST(ThresholdSuggestion, NoSoftTissuePeakIsAClearError) {
  // Bone straight in air: the −100…+300 window holds only the partial-volume ramp between them.
  Volume v = blurred_spheres(10, 10, 0.6);
  try {
    suggest_thresholds(v);
    FAIL() << "expected no soft-tissue peak";
  } catch (const InvalidInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no soft-tissue peak"), std::string::npos) << m;
    EXPECT_NE(m.find("between -100 and 300 HU"), std::string::npos) << m;
  }
  // Nothing at all in the window.
  for (auto& hu : v.voxels) hu = hu < 0 ? -1000 : 1000;
  try {
    suggest_thresholds(v);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no voxels there"), std::string::npos) << e.what();
  }
}

TEST(ThresholdSuggestion, NoAirPeakAndBadOptions) {
  Volume v = blurred_spheres(10, 0, 0.6);
  for (auto& hu : v.voxels) hu = static_cast<std::int16_t>(std::max<int>(hu, -500));
  EXPECT_THROW(suggest_thresholds(v), InvalidInputError);
  ThresholdSuggestionOptions o;
  o.bone_percentile = 20;
  EXPECT_FALSE(o.validate().empty());
  EXPECT_THROW(suggest_thresholds(v, o), ConfigError);
  o = {};
  o.tissue_search_low_hu = -800;  // overlaps the air window
  EXPECT_THROW(suggest_thresholds(v, o), ConfigError);
}

// The bundled phantom: air −1000, soft tissue +60, bone +1000, noise 20 HU, PSF blur (truth.json).
TEST(ThresholdSuggestion, PhantomSampleSkinVolume) {
  const auto path = ivorybill::testing::source_dir() / "data_samples/phantom_sample/tucked/ct.nrrd";
  const Volume v = io::read_volume(path).volume;
  const ThresholdSuggestion s = suggest_thresholds(v);
  EXPECT_NEAR(s.air_peak_hu, -1000, 10);
  EXPECT_NEAR(s.tissue_peak_hu, 60, 10);
  EXPECT_NEAR(s.air_tissue_hu, -470, 10);
  EXPECT_GT(s.tissue_bone_hu, 300);
  EXPECT_LT(s.tissue_bone_hu, 700);
  LabelMap skin = threshold_mask(v, s.air_tissue_hu);
  const std::int64_t filled = fill_holes(skin);
  EXPECT_GT(filled, 0);  // the pneumatic cavities
  const IslandRemoval r = remove_small_components(skin, 50);
  EXPECT_EQ(r.kept, 1) << r.to_json().dump();
  // truth.json volumes.skin_enclosed_mm3 = 322775.5 (body with its cavities).
  EXPECT_NEAR(r.kept_mm3 / 322775.5, 1.0, 0.03) << r.kept_mm3;

  LabelMap bone = threshold_mask(v, s.tissue_bone_hu);
  const IslandRemoval b = remove_small_components(bone, 5);
  EXPECT_GT(b.kept, 10) << b.to_json().dump();  // many separate bones, not the largest region only
}

}  // namespace
}  // namespace ivorybill::volume
