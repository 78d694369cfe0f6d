#include "volume/hu_statistics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

// 10 x 10 x 10 volume: 600 voxels of air (-1000), 300 of soft tissue (+50), 100 of bone (+1000).
Volume three_tissue_volume() {
  Volume v;
  v.geometry.dims = {10, 10, 10};
  v.geometry.spacing = {0.5, 0.5, 2.0};
  v.voxels.resize(1000);
  for (int n = 0; n < 1000; ++n) v.voxels[n] = n < 600 ? -1000 : (n < 900 ? 50 : 1000);
  return v;
}

TEST(HuStatistics, CountsMeanStdPercentilesAndBands) {
  HuStatistics s = compute_hu_statistics(three_tissue_volume(), {10});
  EXPECT_EQ(s.voxel_count, 1000);
  EXPECT_DOUBLE_EQ(s.voxel_volume_mm3, 0.5);
  EXPECT_EQ(s.min_hu, -1000);
  EXPECT_EQ(s.max_hu, 1000);
  const double mean = (600 * -1000.0 + 300 * 50.0 + 100 * 1000.0) / 1000;
  EXPECT_NEAR(s.mean_hu, mean, 1e-9);
  const double var = (600 * std::pow(-1000 - mean, 2) + 300 * std::pow(50 - mean, 2) + 100 * std::pow(1000 - mean, 2)) / 1000;
  EXPECT_NEAR(s.std_hu, std::sqrt(var), 1e-6);
  for (auto [p, hu] : s.percentiles) {
    if (p <= 60) EXPECT_EQ(hu, -1000) << p;
    if (p == 75) EXPECT_EQ(hu, 50);
    if (p == 95 || p == 99) EXPECT_EQ(hu, 1000);
  }
  for (auto [band, f] : s.band_fractions) {
    if (band == "air") EXPECT_DOUBLE_EQ(f, 0.6);
    if (band == "soft_tissue") EXPECT_DOUBLE_EQ(f, 0.3);
    if (band == "bone") EXPECT_DOUBLE_EQ(f, 0.1);
    if (band == "metal") EXPECT_DOUBLE_EQ(f, 0.0);
  }
}

TEST(HuStatistics, HistogramBinsAlignToBinWidthAndSumToVoxels) {
  HuStatistics s = compute_hu_statistics(three_tissue_volume(), {25});
  EXPECT_EQ(s.histogram_first_hu, -1000);
  EXPECT_EQ(s.histogram.size(), 81u);  // -1000 ... 1000 in 25 HU bins
  std::int64_t sum = 0;
  for (auto c : s.histogram) sum += c;
  EXPECT_EQ(sum, 1000);
  EXPECT_EQ(s.histogram[0], 600);
  EXPECT_EQ(s.histogram[(50 + 1000) / 25], 300);
  EXPECT_EQ(s.histogram.back(), 100);
}

TEST(HuStatistics, RejectsBadBinWidthAndEmptyVolume) {
  EXPECT_THROW(compute_hu_statistics(three_tissue_volume(), {0}), ConfigError);
  EXPECT_THROW(compute_hu_statistics(Volume{}, {10}), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
