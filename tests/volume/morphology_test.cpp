#include "volume/morphology.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "volume/mask_fixtures.h"

namespace ivorybill::volume {
namespace {

using volume::testing::count_nonzero;
using volume::testing::empty_mask;

// Brute force: is some voxel with (value != 0) == want within radius (mm) of voxel (i, j, k)?
bool near_brute(const LabelMap& m, std::int64_t i, std::int64_t j, std::int64_t k, bool want, double r) {
  const auto& g = m.geometry;
  for (std::int64_t c = 0; c < g.dims[2]; ++c)
    for (std::int64_t b = 0; b < g.dims[1]; ++b)
      for (std::int64_t a = 0; a < g.dims[0]; ++a) {
        if ((m.at(a, b, c) != 0) != want) continue;
        const glm::dvec3 d = glm::dvec3(a - i, b - j, c - k) * g.spacing;
        if (glm::dot(d, d) <= r * r * (1 + 1e-6)) return true;
      }
  return false;
}

TEST(Morphology, DilationAndErosionMatchBruteForceBallOnAnisotropicGrid) {
  std::mt19937 rng(11);
  for (double density : {0.05, 0.6}) {
    LabelMap m = empty_mask({14, 11, 9}, {0.3, 0.4, 0.7});
    std::bernoulli_distribution on(density);
    for (auto& v : m.voxels) v = on(rng);
    for (double r : {0.5, 1.0, 1.45}) {
      const LabelMap d = dilate_mask(m, r), e = erode_mask(m, r);
      for (std::int64_t k = 0; k < 9; ++k)
        for (std::int64_t j = 0; j < 11; ++j)
          for (std::int64_t i = 0; i < 14; ++i) {
            ASSERT_EQ(d.at(i, j, k), near_brute(m, i, j, k, true, r)) << "dilate r " << r << " at " << i << "," << j << "," << k;
            ASSERT_EQ(e.at(i, j, k), m.at(i, j, k) && !near_brute(m, i, j, k, false, r))
                << "erode r " << r << " at " << i << "," << j << "," << k;
          }
    }
  }
}

// Two 8-voxel cubes joined by a 1-voxel bridge, plus a lone speck.
TEST(Morphology, OpeningCutsThinBridgeAndSpeckKeepsBodies) {
  LabelMap m = empty_mask({30, 12, 12}, {0.5, 0.5, 0.5});
  for (int k = 2; k < 10; ++k)
    for (int j = 2; j < 10; ++j)
      for (int i = 2; i < 28; ++i) m.at(i, j, k) = (i < 10 || i >= 20) || (j == 6 && k == 6);
  m.at(15, 1, 1) = 1;
  const LabelMap o = open_mask(m, 1.0);  // ball of 2 voxels radius
  EXPECT_EQ(o.at(15, 6, 6), 0);          // the bridge
  EXPECT_EQ(o.at(15, 1, 1), 0);          // the speck
  EXPECT_EQ(o.at(5, 5, 5), 1);
  EXPECT_EQ(o.at(24, 5, 5), 1);
  // Opening is anti-extensive: the cube corners round off but no voxel appears.
  for (std::size_t v = 0; v < m.voxels.size(); ++v) ASSERT_LE(o.voxels[v], m.voxels[v]);
  EXPECT_GT(count_nonzero(o), 2 * 8 * 8 * 8 * 0.6);  // edges rounded by a 2-voxel ball
}

TEST(Morphology, ClosingFillsNarrowGapNotWideOne) {
  LabelMap m = empty_mask({40, 12, 12}, {0.5, 0.5, 1.0});
  for (int k = 3; k < 9; ++k)
    for (int j = 3; j < 9; ++j)
      for (int i = 2; i < 38; ++i) m.at(i, j, k) = !(i == 12 || (i >= 24 && i < 30));  // 0.5 mm and 3 mm gaps
  const LabelMap c = close_mask(m, 1.0);
  EXPECT_EQ(c.at(12, 5, 5), 1);
  EXPECT_EQ(c.at(27, 5, 5), 0);
  for (std::size_t v = 0; v < m.voxels.size(); ++v) ASSERT_GE(c.voxels[v], m.voxels[v] != 0);  // extensive
}

TEST(Morphology, ZeroRadiusIsABinaryCopyAndBadRadiusThrows) {
  LabelMap m = empty_mask({4, 4, 4});
  m.at(1, 2, 3) = 7;
  const LabelMap o = open_mask(m, 0);
  EXPECT_EQ(o.at(1, 2, 3), 1);
  EXPECT_EQ(count_nonzero(o), 1);
  EXPECT_EQ(close_mask(m, 0).voxels, o.voxels);
  EXPECT_THROW(open_mask(m, -1), ConfigError);
  EXPECT_THROW(close_mask(m, NAN), ConfigError);
  EXPECT_EQ(count_nonzero(close_mask(empty_mask({4, 4, 4}), 2)), 0);
}

}  // namespace
}  // namespace ivorybill::volume
