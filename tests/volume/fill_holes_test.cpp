#include "volume/fill_holes.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "volume/mask_fixtures.h"

namespace ivorybill::volume {
namespace {

using volume::testing::count_nonzero;
using volume::testing::empty_mask;

// A 12^3 mask holding a hollow box: walls of 1 around a 4 x 4 x 4 cavity at (4…7)^3.
LabelMap hollow_box() {
  LabelMap m = empty_mask({12, 12, 12});
  for (int k = 3; k <= 8; ++k)
    for (int j = 3; j <= 8; ++j)
      for (int i = 3; i <= 8; ++i) m.at(i, j, k) = (i >= 4 && i <= 7 && j >= 4 && j <= 7 && k >= 4 && k <= 7) ? 0 : 1;
  return m;
}

TEST(FillHoles, FillsEnclosedCavity) {
  LabelMap m = hollow_box();
  EXPECT_EQ(fill_holes(m), 64);
  EXPECT_EQ(count_nonzero(m), 6 * 6 * 6);
  EXPECT_EQ(m.at(5, 5, 5), 1);
  EXPECT_EQ(m.at(0, 0, 0), 0);
}

TEST(FillHoles, FaceChannelToOutsideKeepsCavityOpen) {
  LabelMap m = hollow_box();
  m.at(8, 5, 5) = 0;  // a hole in the wall, face-connected to the cavity and to the outside
  EXPECT_EQ(fill_holes(m), 0);
  EXPECT_EQ(m.at(5, 5, 5), 0);
}

TEST(FillHoles, DiagonalCrackDoesNotOpenCavity) {
  LabelMap m = hollow_box();
  // A cavity voxel touching the outside only across an edge: (7,7,5) and (8,8,5) share an edge, not a face.
  m.at(8, 8, 5) = 0;
  EXPECT_EQ(fill_holes(m), 64);  // (8,8,5) is face-connected to the outside, the cavity is not
  EXPECT_EQ(m.at(8, 8, 5), 0);
}

TEST(FillHoles, CavityOpenAtTheVolumeBorderIsNotAHole) {
  LabelMap m = empty_mask({8, 8, 8});
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) m.at(i, j, k) = !(i >= 2 && i <= 5 && j >= 2 && j <= 5);  // a tube along k
  EXPECT_EQ(fill_holes(m), 0);
  m.at(3, 3, 0) = m.at(3, 3, 7) = 1;  // still open through the other tube voxels of the end slices
  EXPECT_EQ(fill_holes(m), 0);
}

TEST(FillHoles, SeveralCavitiesAnisotropicAndFullMask) {
  LabelMap m = empty_mask({20, 9, 7}, {0.3, 0.3, 1.2});
  for (int k = 1; k <= 5; ++k)
    for (int j = 1; j <= 7; ++j)
      for (int i = 1; i <= 18; ++i) m.at(i, j, k) = 1;
  m.at(4, 4, 3) = 0;
  m.at(10, 3, 2) = m.at(11, 3, 2) = 0;
  m.at(16, 6, 4) = 0;
  EXPECT_EQ(fill_holes(m), 4);
  LabelMap full = empty_mask({4, 4, 4});
  for (auto& v : full.voxels) v = 1;
  EXPECT_EQ(fill_holes(full), 0);
  LabelMap none;
  EXPECT_THROW(fill_holes(none), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
