// Local thickness on shapes built in code with partial-volume HU (4³ sub-samples per voxel), at the
// sample phantom's anisotropic spacing 1.04 × 1.04 × 1.667 mm.
#include "volume/local_thickness.h"

#include <algorithm>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "mask_fixtures.h"

namespace ivorybill::volume {
namespace {

using testing::centred_grid;

constexpr double kAir = -1000, kTissue = 60;

// HU of the partial-volume fill of `inside` (a point test in mm LPS), 4³ sub-samples per voxel.
Volume partial_volume(const ImageGeometry& g, const std::function<bool(const glm::dvec3&)>& inside) {
  Volume v;
  v.geometry = g;
  v.voxels.resize(static_cast<std::size_t>(g.voxel_count()));
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        int hits = 0;
        for (int c = 0; c < 4; ++c)
          for (int b = 0; b < 4; ++b)
            for (int a = 0; a < 4; ++a)
              hits += inside(g.index_to_physical(glm::dvec3(i + (a + 0.5) / 4 - 0.5, j + (b + 0.5) / 4 - 0.5,
                                                            k + (c + 0.5) / 4 - 0.5)));
        v.at(i, j, k) = static_cast<std::int16_t>(std::lround(kAir + (kTissue - kAir) * hits / 64.0));
      }
  return v;
}

LabelMap above(const Volume& v, double fraction) {
  LabelMap m;
  m.geometry = v.geometry;
  m.voxels.resize(v.voxels.size());
  for (std::size_t n = 0; n < v.voxels.size(); ++n) m.voxels[n] = v.voxels[n] >= kAir + fraction * (kTissue - kAir);
  return m;
}

// An oblique sheet through the origin, normal (0.3, 0.2, 1) normalised, of the given thickness.
Volume oblique_sheet(double thickness_mm) {
  const ImageGeometry g = centred_grid({40, 40, 24}, {1.04, 1.04, 1.667});
  const glm::dvec3 n = glm::normalize(glm::dvec3(0.3, 0.2, 1.0));
  return partial_volume(g, [&](const glm::dvec3& p) { return std::abs(glm::dot(p, n)) <= thickness_mm / 2; });
}

// Median of min_mm (or cross_mm) over sampled voxels within 12 mm of the origin in x and y.
double median_near_centre(const LocalThickness& t, bool cross) {
  std::vector<double> v;
  for (const auto& s : t.samples) {
    const auto& g = t.grid;
    const std::int64_t i = s.index % g.dims[0], j = (s.index / g.dims[0]) % g.dims[1], k = s.index / (g.dims[0] * g.dims[1]);
    const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
    if (std::abs(p.x) < 12 && std::abs(p.y) < 12) v.push_back(cross ? s.cross_mm : s.min_mm);
  }
  if (v.empty()) return -1;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

LocalThicknessOptions levels() {
  LocalThicknessOptions o;
  o.air_hu = kAir;
  o.tissue_hu = kTissue;
  return o;
}

TEST(LocalThickness, SubVoxelSheetsAreTold) {
  for (double t : {0.3, 1.2, 2.0}) {
    const Volume v = oblique_sheet(t);
    const LocalThickness lt = local_thickness(v, above(v, 0.1), levels());
    ASSERT_FALSE(lt.samples.empty());
    EXPECT_NEAR(median_near_centre(lt, false), t, 0.12 * t + 0.03) << "sheet " << t << " mm";
    // A wide sheet is thin in one direction only.
    EXPECT_GT(median_near_centre(lt, true), 1.45 * t) << "sheet " << t << " mm";
  }
}

TEST(LocalThickness, SlabDeeperThanTheWindowIsNotListed) {
  const Volume v = oblique_sheet(14.0);
  const LabelMap m = above(v, 0.5);
  const LocalThickness lt = local_thickness(v, m, levels());
  std::int64_t mask_voxels = 0;
  for (auto x : m.voxels) mask_voxels += x;
  EXPECT_LT(static_cast<double>(lt.samples.size()), 0.75 * static_cast<double>(mask_voxels));
  const Image<float> dense = lt.min_image(m);
  // The centre voxel is deep: it gets the cap 2 × window.
  EXPECT_FLOAT_EQ(dense.at(20, 20, 12), static_cast<float>(2 * lt.window_mm));
  for (const auto& s : lt.samples) EXPECT_LE(s.min_mm, 2 * lt.window_mm + 1e-6);
}

TEST(LocalThickness, RodIsThinAcross) {
  const ImageGeometry g = centred_grid({40, 40, 24}, {1.04, 1.04, 1.667});
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1.0, 0.4, 0.2));
  const double radius = 0.7;  // the rachis at its root
  const Volume v = partial_volume(g, [&](const glm::dvec3& p) {
    return glm::length(p - glm::dot(p, axis) * axis) <= radius;
  });
  const LocalThickness lt = local_thickness(v, above(v, 0.1), levels());
  // Minimum and cross thickness both about the area over the diameter (π r / 2 = 1.1 mm through the
  // axis, less off it); a sheet of that thickness would have cross > 2 mm.
  EXPECT_LT(median_near_centre(lt, true), 1.7);
  EXPECT_LT(median_near_centre(lt, false), 1.3);
}

TEST(LocalThickness, BadOptionsAndGridsAreErrors) {
  const Volume v = oblique_sheet(1.0);
  LocalThicknessOptions o = levels();
  o.tissue_hu = o.air_hu;
  EXPECT_THROW(local_thickness(v, above(v, 0.5), o), ConfigError);
  o = levels();
  o.window_mm = -1;
  EXPECT_THROW(local_thickness(v, above(v, 0.5), o), ConfigError);
  LabelMap shifted = above(v, 0.5);
  shifted.geometry.origin += glm::dvec3(0.3, 0, 0);
  EXPECT_THROW(local_thickness(v, shifted, levels()), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
