// Ellipsoid fits to synthetic egg-shaped heads of known centre: accuracy, the sphere fit's bias on the
// same patch, sd consistency over seeds, and rejection of degenerate patches.
#include "rig/ellipsoid_fit.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "rig/sphere_fit.h"
#include "support/test_support.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr double pi = 3.14159265358979323846;

glm::dmat3 rotation(const dvec3& axis, double angle_deg) {
  const dvec3 k = glm::normalize(axis);
  const double a = angle_deg * pi / 180.0, c = std::cos(a), s = std::sin(a);
  const glm::dmat3 kx(0, k.z, -k.y, -k.z, 0, k.x, k.y, -k.x, 0);  // columns
  return glm::dmat3(1.0) + s * kx + (1 - c) * kx * kx;
}

// Points on the ellipsoid c + R (a * d) for directions d uniform on the sphere cap of half-angle `half`
// around `dir` (body frame), moved along the surface normal by N(0, sigma).
std::vector<dvec3> egg_points(const dvec3& c, const dvec3& a, const glm::dmat3& R, const dvec3& dir, double half, int n,
                              double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, sigma);
  const dvec3 z = glm::normalize(dir);
  const dvec3 e1 = glm::normalize(glm::cross(z, std::abs(z.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0)));
  const dvec3 e2 = glm::cross(z, e1);
  const double cmin = std::cos(half * pi / 180.0);
  std::vector<dvec3> pts;
  for (int i = 0; i < n; ++i) {
    const double t = cmin + (1 - cmin) * u(rng), phi = 2 * pi * u(rng), s = std::sqrt(1 - t * t);
    const dvec3 d = t * z + s * std::cos(phi) * e1 + s * std::sin(phi) * e2;
    const dvec3 n_body = glm::normalize(d / a);
    pts.push_back(c + R * (a * d + g(rng) * n_body));
  }
  return pts;
}

TEST(EllipsoidFit, RecoversAnEggShapedHead) {
  const dvec3 c(-20.0, 35.0, 110.0), a(8.0, 6.0, 4.5);
  const glm::dmat3 R = rotation(dvec3(1, 2, 3), 35.0);
  const auto pts = egg_points(c, a, R, dvec3(1, 0.5, 0.3), 80.0, 3000, 0.1, 11);
  EllipsoidFitOptions o;
  o.joint = "shoulder_left";
  const EllipsoidFitResult r = fit_ellipsoid(pts, o);
  ASSERT_TRUE(r.identifiable()) << r.estimate.reason;
  const double err = glm::length(r.centre() - c);
  EXPECT_LT(err, 0.1);
  EXPECT_LT(err, 5.0 * r.estimate.sd_mm());
  EXPECT_NEAR(r.semi_axes_mm.x, 8.0, 0.1);
  EXPECT_NEAR(r.semi_axes_mm.y, 6.0, 0.1);
  EXPECT_NEAR(r.semi_axes_mm.z, 4.5, 0.1);
  EXPECT_GT(std::abs(glm::dot(r.axes[0], R[0])), 0.995);  // long axis direction
  EXPECT_TRUE(r.rotation_identifiable);
  EXPECT_NEAR(r.rms_residual_mm, 0.1, 0.015);
  // A guard against a hang or an accidental O(n^2), not a benchmark: measured 3-23 ms, so 500 ms (over 20x) leaves
  // room for a loaded shared machine.
  EXPECT_LT(r.solve_ms, ivorybill::testing::time_limit(500.0));
  // The sphere fit on the same patch misplaces the centre by far more.
  const SphereFitResult s = fit_sphere(pts);
  EXPECT_GT(glm::length(s.centre() - c), 10.0 * err);
  std::printf(
      "ellipsoid fit: 3000 points, %.2f ms, %d iterations, algebraic start %d, error %.4f mm, sd %.4f mm; "
      "sphere fit error %.3f mm\n",
      r.solve_ms, r.iterations, r.algebraic_start, err, r.estimate.sd_mm(), glm::length(s.centre() - c));
}

TEST(EllipsoidFit, ReportedSdMatchesTheErrorOverSeeds) {
  const dvec3 c(1.0, 2.0, 3.0), a(7.0, 5.5, 4.5);
  const glm::dmat3 R = rotation(dvec3(0, 1, 1), 20.0);
  double err2 = 0.0, sd2 = 0.0, maha = 0.0;
  const int seeds = 20;  // over 100 seeds: ratio 1.25, Mahalanobis^2 3.65
  for (int s = 0; s < seeds; ++s) {
    const auto pts = egg_points(c, a, R, dvec3(0, 0, 1), 75.0, 600, 0.2, 300 + s);
    const EllipsoidFitResult r = fit_ellipsoid(pts);
    ASSERT_TRUE(r.identifiable()) << r.estimate.reason;
    const dvec3 e = r.centre() - c;
    err2 += glm::dot(e, e);
    sd2 += r.estimate.sd_mm() * r.estimate.sd_mm();
    maha += glm::dot(e, glm::inverse(r.estimate.covariance) * e);
  }
  const double ratio = std::sqrt(err2 / seeds) / std::sqrt(sd2 / seeds);
  EXPECT_GT(ratio, 0.3);
  EXPECT_LT(ratio, 3.0);
  EXPECT_GT(maha / seeds, 1.0);
  EXPECT_LT(maha / seeds, 6.0);
  std::printf("ellipsoid sd check: rms error / rms sd = %.2f, mean Mahalanobis^2 = %.2f (3 expected)\n", ratio,
              maha / seeds);
}

TEST(EllipsoidFit, SphereDataGiveTheCentreWithAnUndeterminedRotation) {
  const auto pts = egg_points(dvec3(0.0), dvec3(5.0), glm::dmat3(1.0), dvec3(0, 0, 1), 70.0, 1500, 0.1, 5);
  const EllipsoidFitResult r = fit_ellipsoid(pts);
  ASSERT_TRUE(r.identifiable()) << r.estimate.reason;
  EXPECT_LT(glm::length(r.centre()), 0.15);
  EXPECT_FALSE(r.rotation_identifiable);
}

TEST(EllipsoidFit, RejectsDegeneratePatchesWithTheReason) {
  EllipsoidFitOptions o;
  o.joint = "shoulder_right";
  const dvec3 a(8.0, 6.0, 4.5);
  const auto few = fit_ellipsoid(egg_points(dvec3(0.0), a, glm::dmat3(1.0), dvec3(0, 0, 1), 70.0, 20, 0.05, 1), o);
  EXPECT_FALSE(few.identifiable());
  EXPECT_NE(few.estimate.reason.find("20 points"), std::string::npos) << few.estimate.reason;
  const auto cap = fit_ellipsoid(egg_points(dvec3(0.0), a, glm::dmat3(1.0), dvec3(0, 0, 1), 12.0, 800, 0.05, 2), o);
  EXPECT_FALSE(cap.identifiable());
  EXPECT_FALSE(cap.estimate.reason.empty());
  std::vector<dvec3> plane;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) plane.push_back(dvec3(i, 0.3 * i + j, 1.0));
  const auto flat = fit_ellipsoid(plane, o);
  EXPECT_FALSE(flat.identifiable());
  EXPECT_NE(flat.estimate.reason.find("coplanar"), std::string::npos) << flat.estimate.reason;
  try {
    flat.estimate.throw_if_unidentifiable();
    FAIL();
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("shoulder_right: ellipsoid centre not identifiable"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ivorybill::rig
