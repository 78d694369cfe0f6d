// Pneumatic cavities on volumes built in code: a faint-walled air tube in flesh (a pneumatized humerus at
// 1 mm voxels), an air pocket walled by flesh (an air sac), and the outside air.
#include "rig/pneumatic_cavities.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

struct Scene {
  Volume hu;
  LabelMap mask;  // the bone mask a thin-cortex threshold would give: only some of the wall's voxels
};

// 40 x 40 x 50 voxels of 1 mm; flesh (+60 HU) inside a box, air outside. A capsule-shaped bone along z
// (outer radius 3.4 mm, wall 1 voxel at +200 HU, air inside, ends closed) at x = -8, and an air pocket of
// radius 3 mm walled by flesh at x = +9. Every fourth wall voxel is in the bone mask.
Scene scene() {
  Scene s;
  auto& g = s.hu.geometry;
  g.dims = {40, 40, 50};
  g.spacing = dvec3(1.0);
  g.origin = -0.5 * dvec3(39, 39, 49);
  s.hu.voxels.assign(static_cast<std::size_t>(g.voxel_count()), -1000);
  s.mask.geometry = g;
  s.mask.voxels.assign(s.hu.voxels.size(), 0);
  int wall = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const dvec3 p = g.index_to_physical(dvec3(i, j, k));
        std::int16_t v = -1000;
        if (std::abs(p.x) < 17 && std::abs(p.y) < 17 && std::abs(p.z) < 22) v = 60;
        const double zc = std::clamp(p.z, -15.0, 15.0);
        const double d = glm::length(p - dvec3(-8, 0, zc));
        if (d <= 3.4) v = d > 2.4 ? 200 : -1000;
        if (glm::length(p - dvec3(9, 0, 0)) <= 3.0) v = -1000;
        s.hu.at(i, j, k) = v;
        if (v == 200 && (wall++ % 4) == 0) s.mask.at(i, j, k) = 1;
      }
  return s;
}

TEST(PneumaticCavities, FillsTheAirInsideAFaintBoneWallOnly) {
  const Scene s = scene();
  const PneumaticCavityResult r = fill_pneumatic_cavities(s.hu, s.mask);
  EXPECT_EQ(r.interior_air_components, 2);  // the tube's cavity and the flesh pocket; the outside touches the border
  EXPECT_EQ(r.cavities_filled, 1);
  EXPECT_EQ(r.rejected_flesh_wall, 1);
  const auto& g = s.hu.geometry;
  std::int64_t tube = 0, tube_set = 0, pocket_set = 0, outside_set = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const dvec3 p = g.index_to_physical(dvec3(i, j, k));
        const bool set = r.mask.at(i, j, k) != 0;
        const double zc = std::clamp(p.z, -15.0, 15.0);
        if (glm::length(p - dvec3(-8, 0, zc)) <= 3.4)
          tube++, tube_set += set;
        else if (glm::length(p - dvec3(-8, 0, zc)) > 4.8)
          outside_set += set;
        if (glm::length(p - dvec3(9, 0, 0)) <= 4.0) pocket_set += set;
      }
  EXPECT_EQ(tube_set, tube);  // the whole bone, wall and cavity
  EXPECT_EQ(pocket_set, 0);   // the air sac is no bone
  EXPECT_EQ(outside_set, 0);  // nothing farther than a voxel beyond the wall
  // Added: the tube less the wall voxels already in the mask, plus at most the flesh voxels diagonal to the
  // cavity through the wall's gaps (the shell is the cavity's 26-neighbourhood).
  std::int64_t masked = 0;
  for (const auto v : s.mask.voxels) masked += v;
  EXPECT_GE(r.added_voxels, tube - masked);
  EXPECT_LE(r.added_voxels, static_cast<std::int64_t>(1.3 * static_cast<double>(tube - masked)));
  EXPECT_DOUBLE_EQ(r.added_mm3, static_cast<double>(r.added_voxels));
}

TEST(PneumaticCavities, NoBoneNearTheCavityAndBadInput) {
  Scene s = scene();
  std::fill(s.mask.voxels.begin(), s.mask.voxels.end(), 0);  // a bright wall but no bone in the mask
  EXPECT_EQ(fill_pneumatic_cavities(s.hu, s.mask).cavities_filled, 0);
  PneumaticCavityOptions o;
  o.wall_hu = -500;  // below air_hu
  EXPECT_THROW(fill_pneumatic_cavities(s.hu, s.mask, o), ConfigError);
  LabelMap small = s.mask;
  small.geometry.dims = {10, 10, 10};
  small.voxels.assign(1000, 0);
  EXPECT_THROW(fill_pneumatic_cavities(s.hu, small), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::rig
