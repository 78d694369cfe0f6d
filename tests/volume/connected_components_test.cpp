#include "volume/connected_components.h"

#include <array>
#include <queue>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "volume/mask_fixtures.h"

namespace ivorybill::volume {
namespace {

using volume::testing::count_nonzero;
using volume::testing::empty_mask;

void fill_box(LabelMap& m, std::array<int, 3> lo, std::array<int, 3> hi) {  // inclusive
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) m.at(i, j, k) = 1;
}

// Component sizes by breadth-first search, the slow obvious way, sorted largest first.
std::vector<std::int64_t> reference_sizes(const LabelMap& m, bool foreground, bool full) {
  const auto& d = m.geometry.dims;
  std::vector<std::uint8_t> seen(m.voxels.size(), 0);
  std::vector<std::int64_t> sizes;
  for (std::int64_t k = 0; k < d[2]; ++k)
    for (std::int64_t j = 0; j < d[1]; ++j)
      for (std::int64_t i = 0; i < d[0]; ++i) {
        const std::size_t s = m.geometry.linear_index(i, j, k);
        if (seen[s] || (m.voxels[s] != 0) != foreground) continue;
        std::int64_t n = 0;
        std::queue<std::array<std::int64_t, 3>> q;
        q.push({i, j, k});
        seen[s] = 1;
        while (!q.empty()) {
          auto [a, b, c] = q.front();
          q.pop();
          ++n;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int manhattan = std::abs(dx) + std::abs(dy) + std::abs(dz);
                if (manhattan == 0 || (!full && manhattan > 1)) continue;
                const std::int64_t x = a + dx, y = b + dy, z = c + dz;
                if (x < 0 || y < 0 || z < 0 || x >= d[0] || y >= d[1] || z >= d[2]) continue;
                const std::size_t t = m.geometry.linear_index(x, y, z);
                if (seen[t] || (m.voxels[t] != 0) != foreground) continue;
                seen[t] = 1;
                q.push({x, y, z});
              }
        }
        sizes.push_back(n);
      }
  std::sort(sizes.rbegin(), sizes.rend());
  return sizes;
}

std::vector<std::int64_t> run_sizes(const LabelMap& m, bool foreground, Connectivity c) {
  const RunLabelling l = label_runs(m, foreground, c);
  std::vector<std::int64_t> sizes(l.component_count, 0);
  for (std::size_t r = 0; r < l.runs.size(); ++r) sizes[l.component[r]] += l.runs[r].i1 - l.runs[r].i0;
  std::sort(sizes.rbegin(), sizes.rend());
  return sizes;
}

TEST(ConnectedComponents, RunLabellingMatchesBreadthFirstSearchOnRandomMasks) {
  std::mt19937 rng(3);
  for (double density : {0.1, 0.3, 0.5, 0.7}) {
    // Widths of 13 and 37 exercise the 8-byte skipping with ragged tails.
    for (std::array<std::int64_t, 3> dims :
         {std::array<std::int64_t, 3>{13, 9, 7}, std::array<std::int64_t, 3>{37, 11, 6}}) {
      LabelMap m = empty_mask(dims);
      std::bernoulli_distribution on(density);
      for (auto& v : m.voxels) v = on(rng) ? static_cast<std::uint8_t>(1 + rng() % 3) : 0;  // any nonzero is foreground
      for (bool fg : {true, false})
        for (Connectivity c : {Connectivity::faces6, Connectivity::full26})
          EXPECT_EQ(run_sizes(m, fg, c), reference_sizes(m, fg, c == Connectivity::full26))
              << "density " << density << " fg " << fg << " full " << (c == Connectivity::full26);
    }
  }
}

TEST(ConnectedComponents, CornerContactJoinsIn26) {
  LabelMap m = empty_mask({4, 4, 4});
  m.at(1, 1, 1) = m.at(2, 2, 2) = 1;  // corner contact only
  EXPECT_EQ(component_stats(m).size(), 1u);
  EXPECT_EQ(label_runs(m, true, Connectivity::faces6).component_count, 2u);
}

// Three "bones" of 100, 27 and 1 voxels on an anisotropic grid with an origin.
TEST(ConnectedComponents, RemovesOnlyComponentsBelowTheSizeAndReportsStats) {
  LabelMap m = empty_mask({20, 10, 10}, {0.5, 0.5, 2.0});  // voxel 0.5 mm³
  m.geometry.origin = {10, -20, 30};
  fill_box(m, {0, 0, 0}, {9, 9, 0});    // 100 voxels, 50 mm³
  fill_box(m, {12, 2, 4}, {14, 4, 6});  // 27 voxels, 13.5 mm³
  m.at(18, 8, 8) = 1;                   // 1 voxel, 0.5 mm³
  const IslandRemoval r = remove_small_components(m, 10.0);
  EXPECT_EQ(r.kept, 2);
  EXPECT_EQ(r.removed, 1);
  EXPECT_DOUBLE_EQ(r.kept_mm3, 63.5);
  EXPECT_DOUBLE_EQ(r.removed_mm3, 0.5);
  EXPECT_EQ(count_nonzero(m), 127);
  EXPECT_EQ(m.at(18, 8, 8), 0);
  ASSERT_EQ(r.components.size(), 3u);
  const ComponentStats& big = r.components[0];
  EXPECT_EQ(big.voxel_count, 100);
  EXPECT_EQ(big.bbox_min, (std::array<std::int64_t, 3>{0, 0, 0}));
  EXPECT_EQ(big.bbox_max, (std::array<std::int64_t, 3>{9, 9, 0}));
  EXPECT_NEAR(big.centroid_mm.x, 10 + 4.5 * 0.5, 1e-9);
  EXPECT_NEAR(big.centroid_mm.y, -20 + 4.5 * 0.5, 1e-9);
  EXPECT_NEAR(big.centroid_mm.z, 30, 1e-9);
  const ComponentStats& cube = r.components[1];
  EXPECT_EQ(cube.voxel_count, 27);
  EXPECT_NEAR(cube.centroid_mm.x, 10 + 13 * 0.5, 1e-9);
  EXPECT_NEAR(cube.centroid_mm.z, 30 + 5 * 2.0, 1e-9);
  EXPECT_FALSE(r.components[2].kept);
  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["kept"], 2);
  EXPECT_EQ(j["kept_components"].size(), 2u);
  EXPECT_EQ(j["largest_removed_components"].size(), 1u);
}

TEST(ConnectedComponents, ZeroLimitKeepsEverythingAndBadInput) {
  LabelMap m = empty_mask({5, 5, 5});
  m.at(0, 0, 0) = m.at(4, 4, 4) = 1;
  const IslandRemoval r = remove_small_components(m, 0);
  EXPECT_EQ(r.kept, 2);
  EXPECT_EQ(count_nonzero(m), 2);
  EXPECT_THROW(remove_small_components(m, -1), ConfigError);
  LabelMap empty = empty_mask({3, 3, 3});
  EXPECT_THROW(remove_small_components(empty, 1), InvalidInputError);
}

TEST(ConnectedComponents, VoxelMapsCountsBorderAndVoxelLists) {
  LabelMap m = empty_mask({8, 6, 5});
  fill_box(m, {0, 0, 0}, {1, 1, 1});  // touches the border
  fill_box(m, {4, 2, 2}, {5, 3, 2});  // inside
  const RunLabelling l = label_runs(m, true, Connectivity::full26);
  ASSERT_EQ(l.component_count, 2u);
  const std::vector<std::int32_t> c = voxel_components(l);
  EXPECT_EQ(c[m.geometry.linear_index(1, 1, 1)], 0);
  EXPECT_EQ(c[m.geometry.linear_index(5, 3, 2)], 1);
  EXPECT_EQ(c[m.geometry.linear_index(3, 3, 3)], -1);
  EXPECT_EQ(component_voxel_counts(l), (std::vector<std::int64_t>{8, 4}));
  EXPECT_EQ(border_components(l), (std::vector<std::uint8_t>{1, 0}));
  const auto lists = component_voxels(l, {0, 1});
  EXPECT_TRUE(lists[0].empty());
  EXPECT_EQ(lists[1], (std::vector<std::size_t>{m.geometry.linear_index(4, 2, 2), m.geometry.linear_index(5, 2, 2),
                                                m.geometry.linear_index(4, 3, 2), m.geometry.linear_index(5, 3, 2)}));
}

TEST(ConnectedComponents, PaintsTheChosenComponentsOnly) {
  LabelMap m = empty_mask({8, 6, 5});
  fill_box(m, {0, 0, 0}, {1, 1, 1});
  fill_box(m, {4, 2, 2}, {5, 3, 2});
  const RunLabelling l = label_runs(m, true, Connectivity::full26);
  std::vector<std::uint8_t> out(m.voxels.size(), 9);  // voxels outside the chosen component keep their value
  paint_components(l, {0, 1}, 3, out);
  const std::vector<std::int32_t> c = voxel_components(l);
  std::size_t painted = 0;
  for (std::size_t v = 0; v < out.size(); ++v) {
    EXPECT_EQ(out[v], c[v] == 1 ? 3 : 9) << v;
    painted += out[v] == 3;
  }
  EXPECT_EQ(painted, 4u);
}

}  // namespace
}  // namespace ivorybill::volume
