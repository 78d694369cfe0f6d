#include "volume/crop.h"

#include <gtest/gtest.h>

namespace ivorybill::volume {
namespace {

TEST(Crop, BoundsOfNonzeroVoxelsWithMarginAndPlacementKept) {
  LabelMap m;
  m.geometry.dims = {10, 8, 6};
  m.geometry.spacing = {0.5, 1.0, 2.0};
  m.geometry.origin = {-3, 4, 10};
  m.voxels.assign(10 * 8 * 6, 0);
  m.at(3, 2, 1) = 1;
  m.at(6, 5, 4) = 1;
  auto box = nonzero_bounds(m, 1);
  ASSERT_TRUE(box.has_value());
  EXPECT_EQ(box->lo, (std::array<std::int64_t, 3>{2, 1, 0}));
  EXPECT_EQ(box->hi, (std::array<std::int64_t, 3>{8, 7, 6}));  // clipped at the top of k
  LabelMap c = crop(m, *box);
  EXPECT_EQ(c.geometry.dims, (std::array<std::int64_t, 3>{6, 6, 6}));
  EXPECT_EQ(c.at(3 - 2, 2 - 1, 1 - 0), 1);
  EXPECT_EQ(c.at(6 - 2, 5 - 1, 4 - 0), 1);
  // The same physical point before and after cropping.
  glm::dvec3 p = m.geometry.index_to_physical({6, 5, 4}), q = c.geometry.index_to_physical({4, 4, 4});
  EXPECT_NEAR(glm::length(p - q), 0.0, 1e-12);
  IndexBox back = box_in(m.geometry, c.geometry);
  EXPECT_EQ(back.lo, box->lo);
  EXPECT_EQ(back.hi, box->hi);
}

TEST(Crop, EmptyMaskHasNoBounds) {
  LabelMap m;
  m.geometry.dims = {3, 3, 3};
  m.voxels.assign(27, 0);
  EXPECT_FALSE(nonzero_bounds(m, 2).has_value());
}

}  // namespace
}  // namespace ivorybill::volume
