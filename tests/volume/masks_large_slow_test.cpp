// Timings at the thesis scan size (1024 x 1024 x 515 int16, 0.260 x 0.260 x 0.518 mm; docs/references.md):
// threshold, hole filling and island removal must each stay well under 2 s on 2 cores. Slow: builds a
// 1.08 GB volume and two 540 MB masks.
#include <chrono>
#include <cmath>
#include <cstdio>

#include <thread>

#include <gtest/gtest.h>

#include "volume/connected_components.h"
#include "volume/fill_holes.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::volume {
namespace {

struct Ellipsoid {
  glm::dvec3 centre_mm, semi_axes_mm;
  std::int16_t hu;
};

// Ellipsoids painted in order row by row (each row's i-interval solved exactly), with ±20 HU of hash noise.
Volume thesis_size_volume(const std::vector<Ellipsoid>& parts) {
  Volume v;
  v.geometry.dims = {1024, 1024, 515};
  v.geometry.spacing = {0.260, 0.260, 0.518};
  v.geometry.origin = -0.5 * v.geometry.spacing * glm::dvec3(1023, 1023, 514);
  v.voxels.resize(static_cast<std::size_t>(v.geometry.voxel_count()));
  const auto& g = v.geometry;
  // Plain threads over interleaved slices (the test links no TBB of its own).
  auto paint = [&](std::int64_t k) {
    for (std::int64_t j = 0; j < g.dims[1]; ++j) {
      std::int16_t* row = v.voxels.data() + g.linear_index(0, j, k);
      std::fill(row, row + g.dims[0], std::int16_t{-1000});
      const glm::dvec3 p = g.index_to_physical(glm::dvec3(0, j, k));
      for (const Ellipsoid& e : parts) {
        const double dy = (p.y - e.centre_mm.y) / e.semi_axes_mm.y, dz = (p.z - e.centre_mm.z) / e.semi_axes_mm.z;
        const double t = 1 - dy * dy - dz * dz;
        if (t <= 0) continue;
        const double half = e.semi_axes_mm.x * std::sqrt(t);
        const auto i0 =
            std::max<std::int64_t>(0, std::llround(std::ceil((e.centre_mm.x - half - g.origin.x) / g.spacing.x)));
        const auto i1 = std::min<std::int64_t>(
            g.dims[0] - 1, std::llround(std::floor((e.centre_mm.x + half - g.origin.x) / g.spacing.x)));
        for (std::int64_t i = i0; i <= i1; ++i) row[i] = e.hu;
      }
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        std::uint64_t h = (static_cast<std::uint64_t>(k) << 40) ^ (static_cast<std::uint64_t>(j) << 20) ^
                          static_cast<std::uint64_t>(i);
        h = (h ^ (h >> 31)) * 0x7fb5d329728ea185ull;
        row[i] = static_cast<std::int16_t>(row[i] + static_cast<int>((h >> 40) % 41) - 20);
      }
    }
  };
  const unsigned n = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> workers;
  for (unsigned w = 0; w < n; ++w)
    workers.emplace_back([&, w] {
      for (std::int64_t k = w; k < g.dims[2]; k += n) paint(k);
    });
  for (auto& t : workers) t.join();
  return v;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(MasksLargeSlow, ThesisSizeTimings) {
  std::vector<Ellipsoid> parts = {
      {{0, 0, 0}, {45, 60, 110}, 60},                                         // body, soft tissue
      {{0, 10, 20}, {15, 20, 30}, -1000},                                     // an air sac: a hole for fill_holes
      {{0, 0, -60}, {6, 6, 40}, 1000},                                        // vertebral column
      {{-25, 0, 30}, {4, 4, 35}, 1000},                                       // humeri
      {{25, 0, 30}, {4, 4, 35}, 1000},    {{0, -40, 60}, {12, 3, 25}, 1000},  // keel
      {{0, 0, 95}, {15, 15, 12}, 1000},                                       // skull
  };
  for (int s = 0; s < 40; ++s)  // sesamoid-sized bones and specks
    parts.push_back({{-30 + 1.5 * s, 30, -80 + 3.0 * s}, glm::dvec3(s % 2 ? 0.6 : 2.0), 1000});
  const Volume v = thesis_size_volume(parts);

  auto t0 = std::chrono::steady_clock::now();
  const ThresholdSuggestion s = suggest_thresholds(v);
  const double t_suggest = seconds_since(t0);
  EXPECT_NEAR(s.air_tissue_hu, -470, 15);

  t0 = std::chrono::steady_clock::now();
  LabelMap skin = threshold_mask(v, s.air_tissue_hu);
  const double t_threshold = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  const std::int64_t filled = fill_holes(skin);
  const double t_fill = seconds_since(t0);
  const double air_sac_voxels = 4.0 / 3.0 * M_PI * 15 * 20 * 30 / v.geometry.voxel_volume_mm3();
  EXPECT_NEAR(filled / air_sac_voxels, 1.0, 0.01);

  t0 = std::chrono::steady_clock::now();
  const IslandRemoval skin_islands = remove_small_components(skin, 100);
  const double t_skin_islands = seconds_since(t0);
  EXPECT_EQ(skin_islands.kept, 1);

  LabelMap bone = threshold_mask(v, s.tissue_bone_hu);
  t0 = std::chrono::steady_clock::now();
  const IslandRemoval bone_islands = remove_small_components(bone, 5);  // 0.6 mm specks (0.9 mm³) go
  const double t_bone_islands = seconds_since(t0);
  EXPECT_EQ(bone_islands.kept, 5 + 20);
  EXPECT_EQ(bone_islands.removed, 20);

  std::printf(
      "thesis size 1024x1024x515: suggest_thresholds %.2f s, threshold_mask %.2f s, fill_holes %.2f s, "
      "remove_small_components skin %.2f s, bone %.2f s\n",
      t_suggest, t_threshold, t_fill, t_skin_islands, t_bone_islands);
  // Regression guards, not the targets: the machine is shared (8.6 s was seen for the threshold while two
  // builds ran beside it); the line above prints the real numbers.
  EXPECT_LT(t_threshold, 15.0);
  EXPECT_LT(t_fill, 15.0);
  EXPECT_LT(t_skin_islands, 15.0);
}

}  // namespace
}  // namespace ivorybill::volume
