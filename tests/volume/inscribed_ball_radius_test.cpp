#include "volume/inscribed_ball_radius.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "volume/distance_transform.h"
#include "volume/mask_fixtures.h"

namespace ivorybill::volume {
namespace {

// A thick rod (radius 6 voxels) with a thin plate (3 voxels thick) standing out of its side.
LabelMap rod_with_plate() {
  LabelMap m = testing::empty_mask({40, 40, 30}, {1, 1, 1});
  for (std::int64_t k = 2; k < 28; ++k)
    for (std::int64_t j = 0; j < 40; ++j)
      for (std::int64_t i = 0; i < 40; ++i) {
        const double r = std::hypot(i - 12.0, j - 20.0);
        const bool rod = r <= 6.0;
        const bool plate = i > 12 && i < 36 && j >= 19 && j <= 21;
        if (rod || plate) m.at(i, j, k) = 1;
      }
  return m;
}

TEST(InscribedBallRadius, IsConstantAcrossAStructureAndJumpsBetweenStructures) {
  const LabelMap m = rod_with_plate();
  const std::vector<float> dt = distance_to_background_mm(m);
  const std::vector<float> ball = inscribed_ball_radius_mm(m, dt, 0.5);
  const auto& g = m.geometry;
  // The rod's surface voxel has a distance of 1 voxel but lies in the rod's largest ball (radius ~6-7).
  EXPECT_NEAR(dt[g.linear_index(12, 14, 15)], 1.0, 1e-6);
  EXPECT_GT(ball[g.linear_index(12, 14, 15)], 5.5);
  EXPECT_GT(ball[g.linear_index(12, 20, 15)], 5.5);
  // The plate, far from the rod: the radius of a ball filling its 3-voxel thickness (distance 2 at its mid-plane).
  EXPECT_NEAR(ball[g.linear_index(30, 20, 15)], 2.0, 1e-6);
  EXPECT_NEAR(ball[g.linear_index(30, 19, 15)], 2.0, 1e-6);
  EXPECT_EQ(ball[g.linear_index(30, 25, 15)], 0.0f);  // background
}

TEST(InscribedBallRadius, RejectsDistancesOfAnotherGrid) {
  const LabelMap m = rod_with_plate();
  EXPECT_THROW(inscribed_ball_radius_mm(m, std::vector<float>(10, 1.0f), 0.5), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
