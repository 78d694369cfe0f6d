#include "volume/voxel_neighbours.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

namespace ivorybill::volume {
namespace {

std::vector<std::size_t> neighbours_of(const VoxelNeighbours& nb, std::size_t v) {
  std::vector<std::size_t> out;
  nb.for_each(v, [&](std::size_t w, std::size_t) { out.push_back(w); });
  return out;
}

TEST(VoxelNeighbours, InteriorVoxelHas26Or6InIncreasingIndexOrder) {
  ImageGeometry g;
  g.dims = {5, 4, 3};
  const std::size_t v = g.linear_index(2, 1, 1);
  const auto full = neighbours_of(VoxelNeighbours(g, Connectivity::full26), v);
  const auto faces = neighbours_of(VoxelNeighbours(g, Connectivity::faces6), v);
  ASSERT_EQ(full.size(), 26u);
  ASSERT_EQ(faces.size(), 6u);
  EXPECT_TRUE(std::is_sorted(full.begin(), full.end()));
  EXPECT_TRUE(std::is_sorted(faces.begin(), faces.end()));
  EXPECT_EQ(std::set<std::size_t>(faces.begin(), faces.end()),
            (std::set<std::size_t>{g.linear_index(2, 1, 0), g.linear_index(2, 0, 1), g.linear_index(1, 1, 1),
                                   g.linear_index(3, 1, 1), g.linear_index(2, 2, 1), g.linear_index(2, 1, 2)}));
}

TEST(VoxelNeighbours, CornerAndEdgeVoxelsKeepOnlyNeighboursOnTheGrid) {
  ImageGeometry g;
  g.dims = {3, 3, 3};
  const VoxelNeighbours full(g, Connectivity::full26), faces(g, Connectivity::faces6);
  EXPECT_EQ(neighbours_of(full, 0).size(), 7u);  // corner: 2 x 2 x 2 − 1
  EXPECT_EQ(neighbours_of(faces, 0).size(), 3u);
  EXPECT_EQ(neighbours_of(full, g.linear_index(1, 0, 0)).size(), 11u);  // edge: 3 x 2 x 2 − 1
  // A flat grid: no neighbour off the only slice, and none wraps around a row's end.
  ImageGeometry flat;
  flat.dims = {4, 3, 1};
  for (const std::size_t w : neighbours_of(VoxelNeighbours(flat, Connectivity::full26), flat.linear_index(3, 1, 0)))
    EXPECT_GE(w % 4, 2u);
  EXPECT_EQ(neighbours_of(VoxelNeighbours(flat, Connectivity::full26), flat.linear_index(3, 1, 0)).size(), 5u);
}

TEST(VoxelNeighbours, OffsetLengthsAndAnyOf) {
  ImageGeometry g;
  g.dims = {4, 4, 4};
  g.spacing = {1.0, 2.0, 3.0};
  const VoxelNeighbours nb(g, Connectivity::full26);
  EXPECT_NEAR(nb.length_mm(0, g.spacing), std::sqrt(14.0), 1e-12);  // (−1, −1, −1)
  EXPECT_NEAR(nb.length_mm(13, g.spacing), 1.0, 1e-12);             // (+1, 0, 0)
  const std::size_t v = g.linear_index(1, 1, 1);
  EXPECT_TRUE(nb.any_of(v, [&](std::size_t w) { return w == g.linear_index(2, 2, 2); }));
  EXPECT_FALSE(nb.any_of(v, [&](std::size_t w) { return w == v || w == g.linear_index(3, 1, 1); }));
}

}  // namespace
}  // namespace ivorybill::volume
