#include "volume/surface_field.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "volume/fill_holes.h"
#include "volume/mask_fixtures.h"
#include "volume/threshold_mask.h"

namespace ivorybill::volume {
namespace {

TEST(SurfaceField, OnlyOverruledVoxelsChangeAndTheyTakeTheMasksSide) {
  Volume hu;
  hu.geometry.dims = {6, 1, 1};
  hu.voxels = {-1000, -600, -200, 60, -900, 40};
  LabelMap m;
  m.geometry = hu.geometry;
  m.voxels = {0, 1, 1, 1, 1, 0};  // voxel 1, 4 added by the mask; voxel 5 removed; 0, 2, 3 agree
  const Volume f = surface_field(hu, m, -470, -220, -720);
  EXPECT_EQ(f.voxels[0], -1000);  // agree, outside
  EXPECT_EQ(f.voxels[1], -220);   // added: raised to inside
  EXPECT_EQ(f.voxels[2], -200);   // agree, inside (already above inside_hu)
  EXPECT_EQ(f.voxels[3], 60);
  EXPECT_EQ(f.voxels[4], -220);
  EXPECT_EQ(f.voxels[5], -720);   // removed: lowered to outside
}

// A tissue shell with an air cavity: after fill_holes, the field has no crossing of the threshold around
// the cavity, and every edge across the outer surface keeps its exact HU values.
TEST(SurfaceField, FilledCavityVanishesOuterSurfaceUnchanged) {
  Volume hu = testing::blurred_spheres(10, 0, 0.6);
  for (std::int64_t k = 0; k < hu.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < hu.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < hu.geometry.dims[0]; ++i) {
        const double r = glm::length(hu.geometry.index_to_physical(glm::dvec3(i, j, k)));
        if (r < 4) hu.at(i, j, k) = -1000;  // a pneumatic cavity
      }
  const double t = -470;
  LabelMap mask = threshold_mask(hu, t);
  ASSERT_GT(fill_holes(mask), 0);
  const Volume f = surface_field(hu, mask, t, t + 250, t - 250);
  for (std::size_t v = 0; v < hu.voxels.size(); ++v) {
    const double r = glm::length(hu.geometry.index_to_physical(glm::dvec3(
        v % hu.geometry.dims[0], (v / hu.geometry.dims[0]) % hu.geometry.dims[1], v / (hu.geometry.dims[0] * hu.geometry.dims[1]))));
    if (r > 6) ASSERT_EQ(f.voxels[v], hu.voxels[v]) << r;  // the outer skin's neighbourhood is untouched
    if (mask.voxels[v]) {
      ASSERT_GE(f.voxels[v], t);
    } else {
      ASSERT_LT(f.voxels[v], t);
    }
  }
}

TEST(SurfaceField, RejectsBadValuesAndGridMismatch) {
  Volume hu;
  hu.geometry.dims = {2, 1, 1};
  hu.voxels = {0, 0};
  LabelMap m;
  m.geometry = hu.geometry;
  m.voxels = {0, 1};
  EXPECT_THROW(surface_field(hu, m, 0, -10, 10), ConfigError);
  EXPECT_THROW(surface_field(hu, m, 0, 0, -10), ConfigError);
  m.geometry.spacing = {2, 1, 1};
  EXPECT_THROW(surface_field(hu, m, 0, 10, -10), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
