// Marching-squares slice contours and their correspondence on shapes drawn in code: a disc, an annulus
// (outer and hole, nesting, owners) and two discs meeting one larger disc on the next slice.
#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/contour_correspondence.h"
#include "surface/slice_contours.h"

namespace ivorybill::surface {
namespace {

constexpr double pi = 3.14159265358979323846;

// Slices drawn from a 2D signed distance per slice (index space, voxels): HU = 1000 tanh(-d / 1.5).
Volume slices(std::int64_t n, std::int64_t nz, const std::function<double(double, double, std::int64_t)>& sdf) {
  Volume v;
  v.geometry.dims = {n, n, nz};
  v.voxels.resize(static_cast<std::size_t>(v.geometry.voxel_count()));
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i)
        v.at(i, j, k) = static_cast<std::int16_t>(std::lround(1000 * std::tanh(-sdf(i, j, k) / 1.5)));
  return v;
}

TEST(SliceContours, DiscIsOneCounterClockwiseContourOfItsArea) {
  const Volume v = slices(40, 1, [](double x, double y, std::int64_t) { return std::hypot(x - 19.3, y - 20.1) - 12.0; });
  const SliceContours s = extract_slice_contours(v, 0.0, 0, 100);
  ASSERT_EQ(s.contours.size(), 1u);
  EXPECT_FALSE(s.contours[0].hole());
  EXPECT_NEAR(s.contours[0].signed_area, pi * 144.0, 0.01 * pi * 144.0);
  for (const auto& p : s.contours[0].points) EXPECT_NEAR(std::hypot(p.x - 19.3, p.y - 20.1), 12.0, 0.05);
  EXPECT_EQ(s.owner_at(19, 20), 0);
  EXPECT_EQ(s.owner_at(1, 1), -1);
}

TEST(SliceContours, AnnulusHasAHoleInsideItsOuter) {
  const Volume v = slices(40, 1, [](double x, double y, std::int64_t) {
    const double r = std::hypot(x - 20, y - 20);
    return std::max(r - 14.0, 7.0 - r);
  });
  const SliceContours s = extract_slice_contours(v, 0.0, 0, 100);
  ASSERT_EQ(s.contours.size(), 2u);
  const int outer = s.contours[0].hole() ? 1 : 0, hole = 1 - outer;
  EXPECT_TRUE(s.contours[hole].hole());
  EXPECT_EQ(s.contours[hole].parent, outer);
  EXPECT_EQ(s.contours[outer].parent, -1);
  EXPECT_NEAR(-s.contours[hole].signed_area, pi * 49.0, 0.02 * pi * 49.0);
  EXPECT_EQ(s.owner_at(20, 20), hole);   // empty centre
  EXPECT_EQ(s.owner_at(30, 20), outer);  // in the ring
}

TEST(ContourCorrespondence, TwoDiscsMeetOneAndAHoleMatchesOnlyAHole) {
  const Volume v = slices(50, 2, [](double x, double y, std::int64_t k) {
    if (k == 0) return std::min(std::hypot(x - 15, y - 25) - 6.0, std::hypot(x - 35, y - 25) - 6.0);
    const double r = std::hypot(x - 25, y - 25);
    return std::max(r - 18.0, 3.0 - r);  // a big disc with a small hole between the two discs' places
  });
  const SliceContours a = extract_slice_contours(v, 0.0, 0, 100), b = extract_slice_contours(v, 0.0, 1, 100);
  ASSERT_EQ(a.contours.size(), 2u);
  ASSERT_EQ(b.contours.size(), 2u);
  const SlabCorrespondence c = correspond_contours(a, b);
  ASSERT_EQ(c.groups.size(), 2u);  // {both discs, outer} and {hole} alone
  int branching = 0, lonely_hole = 0;
  for (const auto& g : c.groups) {
    if (g.lower.size() == 2 && g.upper.size() == 1) {
      ++branching;
      EXPECT_FALSE(b.contours[static_cast<std::size_t>(g.upper[0])].hole());
    }
    if (g.lower.empty() && g.upper.size() == 1) {
      ++lonely_hole;
      EXPECT_TRUE(b.contours[static_cast<std::size_t>(g.upper[0])].hole());
    }
  }
  EXPECT_EQ(branching, 1);
  EXPECT_EQ(lonely_hole, 1);
}

}  // namespace
}  // namespace ivorybill::surface
