// The symmetry plane of shapes built in code with a known mirror plane: exact recovery when symmetric,
// robust recovery with a one-sided bump (the phantom's yawed keel in small), and clear errors for shapes
// without a single bilateral plane.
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

TEST(SymmetryPlane, RecoversTiltedOffsetPlaneOfSymmetricShape) {
  const auto s = placed_shape(egg_radius, {40.0, 20.0, 25.0}, 23.0, {1.0, 2.0, 3.0}, {12.0, -7.0, 30.0});
  SymmetryPlaneOptions o;
  o.voxel_size_mm = 1.0;
  const auto r = fit_symmetry_plane(s.mesh, o);
  std::printf("symmetric egg: angle %.5f deg, offset %.5f mm, rms %.4f mm, %d iterations, start %.2f deg off\n",
              plane_angle_deg(r.plane, s.truth), plane_offset_mm(s.truth, r.plane), r.rms_residual_mm, r.iterations,
              r.start_to_final_deg);
  std::printf("candidate planes: mean mirror distance %.3f %.3f %.3f mm\n", r.candidate_fit_mm[0],
              r.candidate_fit_mm[1], r.candidate_fit_mm[2]);
  EXPECT_LT(plane_angle_deg(r.plane, s.truth), 0.02);
  EXPECT_LT(plane_offset_mm(s.truth, r.plane), 0.02);
  EXPECT_LT(r.rms_residual_mm, 0.05);
  EXPECT_NEAR(glm::length(r.plane.normal), 1.0, 1e-12);
  EXPECT_GE(r.plane.normal.x, 0.0);  // made to point toward +x (LPS left)
  ASSERT_EQ(r.asymmetry.size(), 1u);
  EXPECT_LT(r.asymmetry[0].summary.p95_mm, 0.05);
  EXPECT_EQ(r.asymmetry[0].vertex_distance_mm.size(), s.mesh.vertices.size());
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
  // The bump shows in the asymmetry: ~0.15 * 20 mm = 3 mm at its top.
  EXPECT_GT(r.asymmetry[0].summary.max_mm, 2.0);
  EXPECT_LT(r.asymmetry[0].summary.mean_mm, 0.3);
}

TEST(SymmetryPlane, CombinesSeveralMeshes) {
  const auto a = placed_shape(egg_radius, {40.0, 20.0, 25.0}, 10.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
  const auto b = placed_shape(egg_radius, {10.0, 6.0, 8.0}, 10.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
  const auto r = fit_symmetry_plane(std::vector<const TriMesh*>{&a.mesh, &b.mesh}, {});
  EXPECT_LT(plane_angle_deg(r.plane, a.truth), 0.05);
  EXPECT_EQ(r.asymmetry.size(), 2u);
}

TEST(SymmetryPlane, NoSymmetryIsAnError) {
  // Lumps in every direction: no mirror plane fits.
  auto lumpy = [](const glm::dvec3& u) {
    const glm::dvec3 c[4] = {glm::normalize(glm::dvec3(0.9, 0.4, 0.1)), glm::normalize(glm::dvec3(-0.2, 0.7, 0.6)),
                             glm::normalize(glm::dvec3(0.1, -0.5, 0.8)), glm::normalize(glm::dvec3(-0.6, -0.3, -0.7))};
    const double a[4] = {0.5, 0.35, 0.45, 0.3};
    double r = 1.0;
    for (int k = 0; k < 4; ++k) r += a[k] * std::exp(-glm::dot(u - c[k], u - c[k]) / 0.15);
    return r;
  };
  const auto s = placed_shape(lumpy, {40.0, 25.0, 20.0}, 0.0, {0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 4);
  try {
    fit_symmetry_plane(s.mesh, {});
    ADD_FAILURE() << "no error for a shape without symmetry";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("no detectable bilateral symmetry"), std::string::npos) << e.what();
  }
}

TEST(SymmetryPlane, AmbiguousOrDegenerateShapesAreErrors) {
  const TriMesh sphere = testing::icosphere({{1.0, 2.0, 3.0}, 20.0}, 3);
  EXPECT_THROW(fit_symmetry_plane(sphere, {}), SolverError);  // every plane through the centre fits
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
  bad.robust_loss_scale_mm = 0.0;
  EXPECT_THROW(fit_symmetry_plane(sphere, bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
