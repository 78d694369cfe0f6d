// The disagreeing regions of a mesh from per-vertex mirror distances: counts, areas, centroids, sides and
// the options' limits, on a sphere whose distances are set by hand.
#include "surface/asymmetry_regions.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A sphere of radius 20 mm with two caps beyond the threshold: a large one around +x (left) with
// distances growing toward its pole, a small one around -y.
struct TwoCaps {
  TriMesh mesh = testing::icosphere({{0.0, 0.0, 0.0}, 20.0}, 4);
  std::vector<double> distance;
  TwoCaps() {
    for (const auto& v : mesh.vertices) {
      const glm::dvec3 u = v / 20.0;
      double d = 0.1;
      if (u.x > std::cos(40.0 * kPi / 180.0)) d = 3.0 + 5.0 * u.x;  // up to 8 mm at the pole
      if (-u.y > std::cos(15.0 * kPi / 180.0)) d = 2.5;             // the small cap
      distance.push_back(d);
    }
  }
};

TEST(AsymmetryRegions, FindsTheCapsWithTheirAreaCentroidAndSide) {
  const TwoCaps s;
  const Plane plane{{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  AsymmetryRegionOptions o;
  o.threshold_voxels = 2.0;
  o.min_area_voxels = 10.0;
  const AsymmetrySummary a = asymmetry_regions(s.mesh, s.distance, plane, 1.0, o);
  EXPECT_DOUBLE_EQ(a.threshold_mm, 2.0);
  ASSERT_EQ(a.region_count, 2u);
  ASSERT_EQ(a.regions.size(), 2u);
  // Cap areas 2 pi R^2 (1 - cos theta): 40 deg -> 588 mm^2, 15 deg -> 85.7 mm^2 (the tessellation's
  // vertex areas make them a few percent off at the edge).
  const AsymmetryRegion& big = a.regions[0];
  EXPECT_NEAR(big.area_mm2, 2.0 * kPi * 400.0 * (1.0 - std::cos(40.0 * kPi / 180.0)), 60.0);
  EXPECT_NEAR(a.regions[1].area_mm2, 2.0 * kPi * 400.0 * (1.0 - std::cos(15.0 * kPi / 180.0)), 25.0);
  // The big cap's centroid lies on +x, at R (1 + cos 40) / 2 = 17.7 mm on the positive side.
  EXPECT_NEAR(big.centroid_mm.x, 20.0 * (1.0 + std::cos(40.0 * kPi / 180.0)) / 2.0, 0.5);
  EXPECT_NEAR(big.centroid_mm.y, 0.0, 0.3);
  EXPECT_NEAR(big.centroid_mm.z, 0.0, 0.3);
  EXPECT_GT(big.side_mm, 17.0);
  EXPECT_NEAR(big.max_mm, 8.0, 0.01);
  EXPECT_GT(big.mean_mm, 3.0 + 5.0 * std::cos(40.0 * kPi / 180.0));
  EXPECT_LT(big.mean_mm, 8.0);
  EXPECT_NEAR(a.regions[1].centroid_mm.y, -19.6, 0.5);
  EXPECT_NEAR(a.regions[1].side_mm, 0.0, 0.5);
  // Fractions: the two caps of the sphere's 5027 mm^2.
  EXPECT_NEAR(a.area_fraction_beyond, (big.area_mm2 + a.regions[1].area_mm2) / (4.0 * kPi * 400.0), 0.01);
  EXPECT_GT(a.vertex_fraction_beyond, 0.1);
  EXPECT_LT(a.vertex_fraction_beyond, 0.15);
  EXPECT_EQ(a.vertices, s.mesh.vertices.size());

  const nlohmann::json j = a.to_json();
  EXPECT_EQ(j["regions"].size(), 2u);
  EXPECT_EQ(j["regions"][0]["side"], "positive (left)");
  EXPECT_NEAR(j["threshold_voxels"].get<double>(), 2.0, 1e-12);
}

TEST(AsymmetryRegions, SmallRegionsAreCountedNotListedAndTheListIsCapped) {
  const TwoCaps s;
  const Plane plane{{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  AsymmetryRegionOptions o;
  o.min_area_voxels = 200.0;  // only the big cap (588 mm^2 at 1 mm voxels)
  AsymmetrySummary a = asymmetry_regions(s.mesh, s.distance, plane, 1.0, o);
  EXPECT_EQ(a.region_count, 2u);
  EXPECT_EQ(a.regions.size(), 1u);
  // In voxels of 2 mm the big cap is 147 voxel faces: below 200, not listed; the threshold is 4 mm.
  a = asymmetry_regions(s.mesh, s.distance, plane, 2.0, o);
  EXPECT_DOUBLE_EQ(a.threshold_mm, 4.0);
  EXPECT_EQ(a.region_count, 1u);  // the small cap (2.5 mm) agrees at 4 mm
  EXPECT_TRUE(a.regions.empty());
  o.min_area_voxels = 0.0;
  o.max_regions = 1;
  a = asymmetry_regions(s.mesh, s.distance, plane, 1.0, o);
  EXPECT_EQ(a.regions.size(), 1u);
  EXPECT_EQ(a.region_count, 2u);
}

TEST(AsymmetryRegions, SymmetricMeshHasNoRegionAndBadInputIsAnError) {
  const TwoCaps s;
  const Plane plane{{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  const std::vector<double> small(s.mesh.vertices.size(), 0.5);
  const AsymmetrySummary a = asymmetry_regions(s.mesh, small, plane, 1.0);
  EXPECT_EQ(a.region_count, 0u);
  EXPECT_EQ(a.vertices_beyond, 0u);
  EXPECT_DOUBLE_EQ(a.area_fraction_beyond, 0.0);
  EXPECT_THROW(asymmetry_regions(s.mesh, std::vector<double>(3, 0.0), plane, 1.0), InvalidInputError);
  EXPECT_THROW(asymmetry_regions(s.mesh, small, plane, 0.0), ConfigError);
  AsymmetryRegionOptions bad;
  bad.threshold_voxels = -1.0;
  EXPECT_THROW(asymmetry_regions(s.mesh, small, plane, 1.0, bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
