// The symmetry plane of shapes built in code with a known mirror plane: exact recovery when symmetric,
// robust recovery with a one-sided bump and with one wing of a small bird turned, the trust verdict and
// its reasons, and clear errors for shapes without a single bilateral plane (random blobs, a sphere, a
// flat plate).
#include "surface/symmetry_plane.h"

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "symmetry_test_shapes.h"

namespace ivorybill::surface {
namespace {

using testing::egg_radius;
using testing::placed_shape;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(SymmetryPlane, RecoversTiltedOffsetPlaneOfSymmetricShape) {
  const auto s = placed_shape(egg_radius, {40.0, 20.0, 25.0}, 23.0, {1.0, 2.0, 3.0}, {12.0, -7.0, 30.0});
  SymmetryPlaneOptions o;
  o.voxel_size_mm = 0.5;
  const auto r = fit_symmetry_plane(s.mesh, o);
  std::printf(
      "symmetric egg: angle %.5f deg, offset %.5f mm, rms %.4f mm, %d iterations, start %s %.2f deg off, "
      "inliers %.3f, stability %.4f deg\n",
      plane_angle_deg(r.plane, s.truth), plane_offset_mm(s.truth, r.plane), r.rms_residual_mm, r.iterations,
      r.start.c_str(), r.start_to_final_deg, r.inlier_fraction, r.stability_deg);
  EXPECT_LT(plane_angle_deg(r.plane, s.truth), 0.02);
  EXPECT_LT(plane_offset_mm(s.truth, r.plane), 0.02);
  EXPECT_LT(r.rms_residual_mm, 0.05);
  EXPECT_NEAR(glm::length(r.plane.normal), 1.0, 1e-12);
  EXPECT_GE(r.plane.normal.x, 0.0);  // made to point toward +x (LPS left)
  EXPECT_GT(r.inlier_fraction, 0.99);
  EXPECT_GT(r.body_inlier_fraction, 0.99);
  EXPECT_LT(r.stability_deg, 0.01);
  EXPECT_TRUE(r.trust.trustworthy);
  EXPECT_TRUE(r.trust.reasons.empty());
  EXPECT_DOUBLE_EQ(r.voxel_size_mm, 0.5);
  EXPECT_GT(r.starts, 100);
  ASSERT_EQ(r.asymmetry.size(), 1u);
  EXPECT_LT(r.asymmetry[0].summary.p95_mm, 0.05);
  EXPECT_EQ(r.asymmetry[0].vertex_distance_mm.size(), s.mesh.vertices.size());
  ASSERT_EQ(r.asymmetry_regions.size(), 1u);
  EXPECT_EQ(r.asymmetry_regions[0].region_count, 0u);
}

TEST(SymmetryPlane, RobustToOneSidedBump) {
  // A bump of 15 % of the radius on the +y side only, over ~6 % of the surface.
  auto bumped = [](const glm::dvec3& u) {
    const glm::dvec3 c = glm::normalize(glm::dvec3(0.3, 0.8, 0.2));
    return egg_radius(u) + 0.15 * std::exp(-glm::dot(u - c, u - c) / 0.03);
  };
  const auto s = placed_shape(bumped, {40.0, 20.0, 25.0}, -31.0, {0.2, -1.0, 0.4}, {-5.0, 3.0, 8.0});
  const auto r = fit_symmetry_plane(s.mesh, {});
  std::printf("bumped egg: angle %.4f deg, offset %.4f mm, median %.4f mm, inliers %.3f, asymmetry max %.2f mm\n",
              plane_angle_deg(r.plane, s.truth), plane_offset_mm(s.truth, r.plane), r.median_abs_residual_mm,
              r.inlier_fraction, r.asymmetry[0].summary.max_mm);
  EXPECT_LT(plane_angle_deg(r.plane, s.truth), 0.3);
  EXPECT_LT(plane_offset_mm(s.truth, r.plane), 0.1);
  // The bump shows in the asymmetry: ~0.15 * 20 mm = 3 mm at its top, and as regions on both sides (the
  // bump, and where its mirror image stands off the other side).
  EXPECT_GT(r.asymmetry[0].summary.max_mm, 2.0);
  EXPECT_LT(r.asymmetry[0].summary.mean_mm, 0.3);
  const AsymmetrySummary& a = r.asymmetry_regions[0];
  ASSERT_GE(a.regions.size(), 1u);
  EXPECT_GT(a.area_fraction_beyond, 0.005);
  EXPECT_LT(a.area_fraction_beyond, 0.12);
  EXPECT_GT(a.regions.front().max_mm, 2.0);
}

TEST(SymmetryPlane, CombinesSeveralMeshes) {
  const auto a = placed_shape(egg_radius, {40.0, 20.0, 25.0}, 10.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
  const auto b = placed_shape(egg_radius, {10.0, 6.0, 8.0}, 10.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
  const auto r = fit_symmetry_plane(std::vector<const TriMesh*>{&a.mesh, &b.mesh}, {});
  EXPECT_LT(plane_angle_deg(r.plane, a.truth), 0.05);
  EXPECT_EQ(r.asymmetry.size(), 2u);
  EXPECT_EQ(r.asymmetry_regions.size(), 2u);
}

// One wing of the small bird turned about its root: the plane stays on the body; the wings disagree.
TEST(SymmetryPlane, SmallBirdWithOneWingTurnedKeepsItsPlane) {
  const auto symmetric = testing::small_bird(0.0);
  SymmetryPlaneOptions o;
  o.voxel_size_mm = 0.5;
  const auto r0 = fit_symmetry_plane(symmetric.mesh, o);
  EXPECT_LT(plane_angle_deg(r0.plane, symmetric.truth), 0.05);
  for (double turn : {20.0, 45.0, 70.0}) {
    const auto s = testing::small_bird(turn);
    const auto r = fit_symmetry_plane(s.mesh, o);
    std::printf(
        "small bird, left wing turned %.0f deg: angle %.4f deg, offset %.4f mm, inliers %.3f (body %.3f), "
        "stability %.4f deg, %s; %.1f %% of the surface beyond 2 voxels\n",
        turn, plane_angle_deg(r.plane, s.truth), plane_offset_mm(s.truth, r.plane), r.inlier_fraction,
        r.body_inlier_fraction, r.stability_deg, r.trust.trustworthy ? "trustworthy" : "not trustworthy",
        100.0 * r.asymmetry_regions[0].area_fraction_beyond);
    EXPECT_LT(plane_angle_deg(r.plane, s.truth), 0.5) << turn;
    EXPECT_LT(plane_offset_mm(s.truth, r.plane), 0.25) << turn;
    EXPECT_TRUE(r.trust.trustworthy) << turn;
    EXPECT_LT(r.inlier_fraction, 0.95) << turn;                            // the wings are not symmetric any more ...
    EXPECT_GT(r.asymmetry_regions[0].area_fraction_beyond, 0.05) << turn;  // ... and the asymmetry says where
  }
}

TEST(SymmetryPlane, TrustCriteriaNameTheirLimits) {
  const auto s = testing::small_bird(45.0);
  SymmetryPlaneOptions o;
  o.voxel_size_mm = 0.5;
  o.min_body_inlier_fraction = 1.0;
  o.max_inlier_rms_voxels = 1e-6;
  o.max_instability_deg = 1e-9;
  const auto r = fit_symmetry_plane(s.mesh, o);
  EXPECT_LT(plane_angle_deg(r.plane, s.truth), 0.5);  // the plane is the same; only the verdict changes
  EXPECT_FALSE(r.trust.trustworthy);
  ASSERT_EQ(r.trust.reasons.size(), 3u);
  EXPECT_TRUE(contains(r.trust.reasons[0], "min_body_inlier_fraction")) << r.trust.reasons[0];
  EXPECT_TRUE(contains(r.trust.reasons[1], "max_inlier_rms_voxels")) << r.trust.reasons[1];
  EXPECT_TRUE(contains(r.trust.reasons[2], "max_instability_deg")) << r.trust.reasons[2];
  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["trust"]["trustworthy"], false);
  EXPECT_EQ(j["trust"]["reasons"].size(), 3u);
  for (const char* key : {"plane", "inlier_fraction", "body_inlier_fraction", "inlier_rms_voxels", "stability_deg",
                          "candidates", "start", "asymmetry"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_FALSE(j["candidates"].empty());
  EXPECT_TRUE(j["asymmetry"][0].contains("regions"));
}

TEST(SymmetryPlane, NoSymmetryIsAnError) {
  // Random blobs: many lumps of random place, height and width on a sphere; and an ellipsoid with four
  // broad lumps, whose bare part keeps the ellipsoid's three mirror planes (so it is ambiguous at best).
  for (const auto& [lumps, seed] : {std::pair<int, std::uint32_t>{30, 1u}, {30, 3u}, {80, 5u}}) {
    const auto s =
        placed_shape(testing::random_blob(lumps, seed), {30.0, 25.0, 20.0}, 0.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
    try {
      fit_symmetry_plane(s.mesh, {});
      ADD_FAILURE() << "no error for a random blob (" << lumps << " lumps, seed " << seed << ")";
    } catch (const SolverError& e) {
      std::printf("random blob, %d lumps, seed %u: %s\n", lumps, seed, e.what());
      EXPECT_TRUE(contains(e.what(), "no detectable bilateral symmetry")) << e.what();
    }
  }
  auto lumpy = [](const glm::dvec3& u) {
    const glm::dvec3 c[4] = {glm::normalize(glm::dvec3(0.9, 0.4, 0.1)), glm::normalize(glm::dvec3(-0.2, 0.7, 0.6)),
                             glm::normalize(glm::dvec3(0.1, -0.5, 0.8)), glm::normalize(glm::dvec3(-0.6, -0.3, -0.7))};
    const double a[4] = {0.5, 0.35, 0.45, 0.3};
    double r = 1.0;
    for (int k = 0; k < 4; ++k) r += a[k] * std::exp(-glm::dot(u - c[k], u - c[k]) / 0.15);
    return r;
  };
  const auto s = placed_shape(lumpy, {40.0, 25.0, 20.0}, 0.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
  EXPECT_THROW(fit_symmetry_plane(s.mesh, {}), SolverError);
}

TEST(SymmetryPlane, AmbiguousOrDegenerateShapesAreErrors) {
  const TriMesh sphere = testing::icosphere({{1.0, 2.0, 3.0}, 20.0}, 3);
  try {
    fit_symmetry_plane(sphere, {});  // every plane through the centre fits
    ADD_FAILURE() << "no error for a sphere";
  } catch (const SolverError& e) {
    EXPECT_TRUE(contains(e.what(), "ambiguous")) << e.what();
  }
  TriMesh flat;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) flat.vertices.push_back({i * 1.0, j * 2.0, 0.0});
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) {
      const int v = i * 10 + j;
      flat.triangles.push_back({v, v + 10, v + 11});
      flat.triangles.push_back({v, v + 11, v + 1});
    }
  EXPECT_THROW(fit_symmetry_plane(flat, {}), SolverError);
  EXPECT_THROW(fit_symmetry_plane(TriMesh{}, {}), InvalidInputError);
  SymmetryPlaneOptions bad;
  bad.robust_loss_scale_voxels = 0.0;
  EXPECT_THROW(fit_symmetry_plane(sphere, bad), ConfigError);
  bad = {};
  bad.min_inlier_fraction = 1.5;
  EXPECT_THROW(fit_symmetry_plane(sphere, bad), ConfigError);
  bad = {};
  bad.regions.threshold_voxels = 0.0;
  EXPECT_THROW(fit_symmetry_plane(sphere, bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
