// Dice and label fractions on small hand-made label maps.
#include "volume/mask_overlap.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

LabelMap map_of(std::vector<std::uint8_t> v) {
  LabelMap m;
  m.geometry.dims = {static_cast<std::int64_t>(v.size()), 1, 1};
  m.voxels = std::move(v);
  return m;
}

TEST(MaskOverlap, DiceAndLabelFractions) {
  const LabelMap a = map_of({1, 1, 1, 0, 0, 0}), b = map_of({0, 1, 1, 1, 0, 0});
  EXPECT_DOUBLE_EQ(dice_coefficient(a, b), 2.0 * 2 / 6);
  EXPECT_DOUBLE_EQ(dice_coefficient(a, a), 1.0);
  EXPECT_DOUBLE_EQ(dice_coefficient(map_of({0, 0}), map_of({0, 0})), 0.0);
  const LabelMap labels = map_of({3, 3, 5, 5, 5, 0});
  EXPECT_DOUBLE_EQ(fraction_of_label_in(a, labels, 3), 1.0);
  EXPECT_DOUBLE_EQ(fraction_of_label_in(a, labels, 5), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(fraction_of_label_in(a, labels, 7), 0.0);
  EXPECT_THROW(dice_coefficient(a, map_of({1})), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
