#include "volume/threshold_mask.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

Volume ramp(int first_hu, int count) {
  Volume v;
  v.geometry.dims = {count, 1, 1};
  for (int n = 0; n < count; ++n) v.voxels.push_back(static_cast<std::int16_t>(first_hu + n));
  return v;
}

TEST(ThresholdMask, LowInclusiveHighExclusiveFractional) {
  const Volume v = ramp(-5, 11);  // -5 … 5
  LabelMap m = threshold_mask(v, 0);
  EXPECT_TRUE(m.geometry.same_grid(v.geometry));
  for (int n = 0; n < 11; ++n) EXPECT_EQ(m.voxels[n], n >= 5 ? 1 : 0) << n;
  m = threshold_mask(v, -0.5, 2.0);  // HU 0, 1
  for (int n = 0; n < 11; ++n) EXPECT_EQ(m.voxels[n], (n == 5 || n == 6) ? 1 : 0) << n;
  m = threshold_mask(v, -2.5, 1.5);  // HU -2 … 1
  for (int n = 0; n < 11; ++n) EXPECT_EQ(m.voxels[n], (n >= 3 && n <= 6) ? 1 : 0) << n;
}

TEST(ThresholdMask, NothingOrEverythingIsAnErrorNamingThresholdCountAndRange) {
  const Volume v = ramp(-1024, 75);  // -1024 … -950
  try {
    threshold_mask(v, -300);
    FAIL();
  } catch (const InvalidInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("threshold -300 HU selects 0 of 75 voxels"), std::string::npos) << m;
    EXPECT_NE(m.find("-1024…-950 HU"), std::string::npos) << m;
  }
  try {
    threshold_mask(v, -2000);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("selects 75 of 75 voxels (all)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(threshold_mask(v, -1000, -1000.0), ConfigError);
  EXPECT_THROW(threshold_mask(v, NAN), ConfigError);
  EXPECT_THROW(threshold_mask(Volume{}, 0), InvalidInputError);
}

TEST(ThresholdMask, CancelledByProgress) {
  const Volume v = ramp(-5, 11);
  EXPECT_THROW(threshold_mask(v, 0, {}, [](std::string_view, double) { return false; }), CancelledError);
}

}  // namespace
}  // namespace ivorybill::volume
