// The covariance helpers of centre estimates: an sd floor over the determined directions, and the sd across
// a line, on covariances whose eigen-structure is known.
#include "rig/centre_estimate.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ivorybill::rig {
namespace {

// diag(a, b, c) turned by 30 deg about z.
glm::dmat3 turned_diagonal(double a, double b, double c) {
  const double t = 30.0 * 3.14159265358979323846 / 180.0;
  glm::dmat3 r(1.0);
  r[0][0] = std::cos(t), r[0][1] = std::sin(t), r[1][0] = -std::sin(t), r[1][1] = std::cos(t);
  glm::dmat3 d(0.0);
  d[0][0] = a, d[1][1] = b, d[2][2] = c;
  return r * d * glm::transpose(r);
}

TEST(CentreEstimate, SdFloorRaisesOnlyTheSmallDeterminedDirections) {
  CentreEstimate e;
  e.covariance = turned_diagonal(0.01, 4.0, unidentified_variance_mm2);  // sds 0.1, 2 mm and undetermined
  const CentreEstimate f = with_sd_floor(e, 0.5);
  // The 0.1 mm direction rises to 0.5 mm; the 2 mm one and the undetermined one keep their variance.
  const glm::dmat3 expected = turned_diagonal(0.25, 4.0, unidentified_variance_mm2);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(f.covariance[i][j], expected[i][j], 1e-6 * (1.0 + std::abs(expected[i][j])));
  // No floor: unchanged.
  EXPECT_EQ(with_sd_floor(e, 0.0).covariance, e.covariance);
}

TEST(CentreEstimate, SdAcrossALineIgnoresTheSpreadAlongIt) {
  const glm::dmat3 c = turned_diagonal(1.0, 9.0, 100.0);  // sds 1, 3, 10 mm; the 10 mm one along z
  EXPECT_NEAR(sd_across(c, {0.0, 0.0, 1.0}), 3.0, 1e-9);
  // Across the turned x axis: the 3 mm and 10 mm directions remain, the larger counts.
  const double t = 30.0 * 3.14159265358979323846 / 180.0;
  EXPECT_NEAR(sd_across(c, {std::cos(t), std::sin(t), 0.0}), 10.0, 1e-9);
}

}  // namespace
}  // namespace ivorybill::rig
