// Hysteresis bone mask on a volume built in code: a thick bone (1000 HU) carrying a faint thin shaft
// (300 HU, as a sub-voxel cortex looks), a faint blob not attached to any bone, and soft tissue.
#include "volume/thin_cortex_bone_mask.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

Volume scene() {
  Volume v;
  v.geometry.dims = {40, 20, 20};
  v.voxels.assign(static_cast<std::size_t>(v.geometry.voxel_count()), 60);  // soft tissue
  auto box = [&](int i0, int i1, int j0, int j1, int k0, int k1, std::int16_t hu) {
    for (int k = k0; k < k1; ++k)
      for (int j = j0; j < j1; ++j)
        for (int i = i0; i < i1; ++i) v.at(i, j, k) = hu;
  };
  box(2, 10, 5, 15, 5, 15, 1000);  // thick bone: 8 x 10 x 10 = 800 voxels
  box(10, 11, 5, 15, 5, 15, 300);  // its blurred edge toward the shaft: one faint layer (100 voxels)
  box(11, 30, 9, 11, 9, 11, 300);  // thin faint shaft attached through that edge: 19 x 2 x 2 = 76 voxels
  box(33, 37, 9, 11, 9, 11, 300);  // faint blob, not attached: 16 voxels
  return v;
}

std::int64_t count(const LabelMap& m) {
  std::int64_t n = 0;
  for (auto x : m.voxels) n += x != 0;
  return n;
}

TEST(ThinCortexBoneMask, KeepsFaintBoneConnectedToCoreOnly) {
  const Volume v = scene();
  ThinCortexOptions o{530, 250, false};
  const ThinCortexMask keep_all = thin_cortex_bone_mask(v, o);
  EXPECT_EQ(keep_all.core_voxels, 800);
  EXPECT_EQ(keep_all.added_voxels, 100 + 76);  // edge layer and shaft; not the detached blob
  EXPECT_EQ(count(keep_all.mask), 976);
  EXPECT_EQ(keep_all.mask.at(35, 10, 10), 0);
  EXPECT_EQ(keep_all.mask.at(20, 10, 10), 1);
  o.drop_core_halo = true;
  const ThinCortexMask no_halo = thin_cortex_bone_mask(v, o);
  EXPECT_EQ(no_halo.halo_voxels, 100);  // the edge layer touches the core; the shaft starts a voxel beyond it
  EXPECT_EQ(no_halo.added_voxels, 76);
  EXPECT_EQ(no_halo.mask.at(10, 10, 10), 0);
  EXPECT_EQ(no_halo.mask.at(11, 10, 10), 1);
}

TEST(ThinCortexBoneMask, BadOptionsAndNoCore) {
  const Volume v = scene();
  EXPECT_THROW(thin_cortex_bone_mask(v, {300, 400, true}), ConfigError);
  EXPECT_THROW(thin_cortex_bone_mask(v, {2000, 250, true}), InvalidInputError);
}

// A thin shaft at coarse voxels: a faint rod two voxels across whose wall reaches the core threshold only in a few
// spots along it. With CoreHalo::core_sheets the blurred edge of thick bone goes; the shaft's faint voxels beside its
// own spots stay, so it stays one piece. Dropped beside any core (any_core, what the rig separates) it falls into
// pieces.
TEST(ThinCortexBoneMask, AThinShaftsFaintWallStaysBesideItsOwnCoreSpots) {
  Volume v = scene();
  for (int i = 14; i < 30; i += 5) v.at(i, 9, 9) = 600;  // core spots along the shaft (x = 14, 19, 24, 29)
  ThinCortexOptions o{530, 250, true};                   // core_sheets
  const ThinCortexMask thin = thin_cortex_bone_mask(v, o);
  EXPECT_EQ(thin.halo_voxels, 100);  // the thick bone's edge layer alone
  for (int i = 11; i < 30; ++i) EXPECT_EQ(thin.mask.at(i, 10, 10), 1) << i;
  // any_core gives the thin mask with those voxels dropped.
  o.halo = CoreHalo::any_core;
  const LabelMap by_any_core = thin_cortex_bone_mask(v, o).mask;
  LabelMap separated = thin.mask;
  const std::int64_t dropped = drop_faint_beside_core(v, o.core_hu, CoreHalo::any_core, separated);
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(separated.at(13, 10, 10), 0);  // beside the spot at x = 14
  EXPECT_EQ(separated.at(16, 10, 10), 1);  // between spots
  EXPECT_EQ(separated.at(14, 9, 9), 1);    // the spot itself
  EXPECT_EQ(separated.voxels, by_any_core.voxels);
  LabelMap other_grid = thin.mask;
  other_grid.geometry.dims[0] -= 1;
  EXPECT_THROW(drop_faint_beside_core(v, o.core_hu, CoreHalo::any_core, other_grid), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
