#include "volume/distance_transform.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "volume/mask_fixtures.h"

namespace ivorybill::volume {
namespace {

// Distance to the nearest site by trying every voxel (and, with border sites, the layer outside the volume).
double brute_force_mm(const LabelMap& m, std::int64_t i, std::int64_t j, std::int64_t k, bool border_sites) {
  const auto& g = m.geometry;
  double best = std::numeric_limits<double>::infinity();
  for (std::int64_t c = -1; c <= g.dims[2]; ++c)
    for (std::int64_t b = -1; b <= g.dims[1]; ++b)
      for (std::int64_t a = -1; a <= g.dims[0]; ++a) {
        const bool outside = a < 0 || b < 0 || c < 0 || a >= g.dims[0] || b >= g.dims[1] || c >= g.dims[2];
        if (outside ? !border_sites : m.at(a, b, c) != 0) continue;
        best = std::min(best, glm::length(glm::dvec3(a - i, b - j, c - k) * g.spacing));
      }
  return best;
}

LabelMap random_blobs(std::uint32_t seed) {
  LabelMap m = testing::empty_mask({13, 9, 7}, {0.7, 1.1, 1.9});
  std::mt19937 rng(seed);
  std::bernoulli_distribution on(0.8);
  for (auto& v : m.voxels) v = on(rng);
  return m;
}

TEST(DistanceTransform, MatchesBruteForceWithAndWithoutBorderSites) {
  for (std::uint32_t seed : {1u, 2u}) {
    const LabelMap m = random_blobs(seed);
    const auto& d = m.geometry.dims;
    const std::vector<float> to_background = distance_to_background_mm(m);
    IndexBox all;
    all.hi = d;
    const std::vector<float> inner = squared_distance_mm2(m, DistanceSites::background, all, BeyondBox::no_sites);
    for (std::int64_t k = 0; k < d[2]; ++k)
      for (std::int64_t j = 0; j < d[1]; ++j)
        for (std::int64_t i = 0; i < d[0]; ++i) {
          const std::size_t v = m.geometry.linear_index(i, j, k);
          EXPECT_NEAR(to_background[v], brute_force_mm(m, i, j, k, true), 1e-4) << i << " " << j << " " << k;
          EXPECT_NEAR(std::sqrt(inner[v]), brute_force_mm(m, i, j, k, false), 1e-4) << i << " " << j << " " << k;
        }
  }
}

TEST(DistanceTransform, BoxLocalForegroundSitesAndEmptyBox) {
  LabelMap m = testing::empty_mask({20, 20, 20}, {1, 1, 1});
  m.at(10, 10, 10) = 1;
  IndexBox box;
  box.lo = {8, 9, 10};
  box.hi = {13, 12, 11};
  const std::vector<float> d = squared_distance_mm2(m, DistanceSites::foreground, box, BeyondBox::no_sites);
  ASSERT_EQ(d.size(), 5u * 3u * 1u);
  EXPECT_FLOAT_EQ(d[(1 * 5) + 2], 0.0f);  // (10, 10, 10)
  EXPECT_FLOAT_EQ(d[0], 4.0f + 1.0f);     // (8, 9, 10)
  // No site in the box and none beyond: every distance is infinite.
  box.lo = {0, 0, 0};
  box.hi = {3, 3, 3};
  for (const float x : squared_distance_mm2(m, DistanceSites::foreground, box, BeyondBox::no_sites))
    EXPECT_TRUE(std::isinf(x));
}

}  // namespace
}  // namespace ivorybill::volume
