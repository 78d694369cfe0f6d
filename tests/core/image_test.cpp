#include "core/image.h"

#include <gtest/gtest.h>

namespace ivorybill {
namespace {

TEST(ImageGeometry, IndexAndPhysicalRoundTrip) {
  ImageGeometry g;
  g.dims = {4, 5, 6};
  g.spacing = {0.26, 0.26, 0.518};
  g.origin = {-10.0, 5.0, 2.0};
  g.direction = glm::dmat3(glm::dvec3(0, 1, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 0, 1));  // columns
  glm::dvec3 p = g.index_to_physical({1, 2, 3});
  EXPECT_NEAR(p.x, -10.0 - 2 * 0.26, 1e-12);
  EXPECT_NEAR(p.y, 5.0 + 1 * 0.26, 1e-12);
  EXPECT_NEAR(p.z, 2.0 + 3 * 0.518, 1e-12);
  glm::dvec3 ijk = g.physical_to_index(p);
  EXPECT_NEAR(ijk.x, 1, 1e-12);
  EXPECT_NEAR(ijk.y, 2, 1e-12);
  EXPECT_NEAR(ijk.z, 3, 1e-12);
  EXPECT_EQ(g.voxel_count(), 120);
  EXPECT_EQ(g.linear_index(1, 2, 3), static_cast<std::size_t>(1 + 4 * (2 + 5 * 3)));
}

}  // namespace
}  // namespace ivorybill
