// Sphere fits to synthetic ball-joint caps of known centre: accuracy against the truth, the reported sd
// against the actual error over seeds, robustness to stray points, and rejection of degenerate patches.
#include "rig/sphere_fit.h"

#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr double pi = 3.14159265358979323846;

// n points uniform by area on the cap of half-angle `half_angle_deg` around `axis` of the sphere (c, r),
// moved along the normal by N(0, sigma).
std::vector<dvec3> cap_points(const dvec3& c, double r, const dvec3& axis, double half_angle_deg, int n, double sigma,
                              unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, sigma);
  const dvec3 a = glm::normalize(axis);
  const dvec3 e1 = glm::normalize(glm::cross(a, std::abs(a.x) < 0.9 ? dvec3(1, 0, 0) : dvec3(0, 1, 0)));
  const dvec3 e2 = glm::cross(a, e1);
  const double cmin = std::cos(half_angle_deg * pi / 180.0);
  std::vector<dvec3> pts;
  for (int i = 0; i < n; ++i) {
    const double z = cmin + (1.0 - cmin) * u(rng), phi = 2.0 * pi * u(rng), s = std::sqrt(1.0 - z * z);
    const dvec3 d = z * a + s * std::cos(phi) * e1 + s * std::sin(phi) * e2;
    pts.push_back(c + (r + g(rng)) * d);
  }
  return pts;
}

TEST(SphereFit, RecoversTheCentreOfANoisyCap) {
  const dvec3 c(12.0, -40.0, 85.0);
  const auto pts = cap_points(c, 6.0, dvec3(1, 0.3, -0.2), 60.0, 2000, 0.1, 1);
  SphereFitOptions o;
  o.joint = "shoulder_left";
  const auto t0 = std::chrono::steady_clock::now();
  const SphereFitResult r = fit_sphere(pts, o);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.identifiable()) << r.estimate.reason;
  EXPECT_LT(glm::length(r.centre() - c), 5.0 * r.estimate.sd_mm());
  EXPECT_LT(glm::length(r.centre() - c), 0.05);
  EXPECT_NEAR(r.radius_mm, 6.0, 0.03);
  EXPECT_NEAR(r.rms_residual_mm, 0.1, 0.01);
  EXPECT_NEAR(r.residual_sd_mm, 0.1, 0.01);
  EXPECT_NEAR(r.cap_half_angle_deg, 57.0, 3.0);  // 95th percentile of a 60 deg cap
  EXPECT_EQ(r.points_used, 2000);
  // A guard against a hang or an accidental O(n^2), not a benchmark: measured 3-23 ms, so 500 ms (over 20x) leaves
  // room for a loaded shared machine.
  EXPECT_LT(ms, 500.0);
  EXPECT_LT(r.solve_ms, ivorybill::testing::time_limit(500.0));
  std::printf("sphere fit: 2000 points, %.2f ms, error %.4f mm, sd %.4f mm\n", r.solve_ms, glm::length(r.centre() - c),
              r.estimate.sd_mm());
}

TEST(SphereFit, ReportedSdMatchesTheErrorOverSeeds) {
  const dvec3 c(0.0, 10.0, -5.0);
  const double sigma = 0.2;
  double err2 = 0.0, sd2 = 0.0, maha = 0.0;
  const int seeds = 40;
  for (int s = 0; s < seeds; ++s) {
    const auto pts = cap_points(c, 5.0, dvec3(0, 0, 1), 50.0, 400, sigma, 100 + s);
    const SphereFitResult r = fit_sphere(pts);
    ASSERT_TRUE(r.identifiable()) << r.estimate.reason;
    const dvec3 e = r.centre() - c;
    err2 += glm::dot(e, e);
    sd2 += r.estimate.sd_mm() * r.estimate.sd_mm();
    maha += glm::dot(e, glm::inverse(r.estimate.covariance) * e);
  }
  const double ratio = std::sqrt(err2 / seeds) / std::sqrt(sd2 / seeds);
  EXPECT_GT(ratio, 0.3);
  EXPECT_LT(ratio, 3.0);
  // Mahalanobis^2 of the error is chi^2 with 3 dof when the covariance is right: mean 3.
  EXPECT_GT(maha / seeds, 1.5);
  EXPECT_LT(maha / seeds, 5.0);
  std::printf("sphere sd check: rms error / rms sd = %.2f, mean Mahalanobis^2 = %.2f (3 expected)\n", ratio,
              maha / seeds);
}

TEST(SphereFit, CorrelatedNoiseInflatesTheSdToTheError) {
  // The error of a voxel-mask surface is shared by the points of a few voxels: here the cap is cut into cells
  // of 1 mm and all points of a cell move along the normal by the same N(0, 0.2) offset. As if independent,
  // the fit's sd is sqrt(points per cell) too small; with correlation_length_mm = the cell size, the
  // cluster-robust covariance sees the shared errors.
  const dvec3 c(0.0, 10.0, -5.0);
  const double cell = 1.0;
  double err2 = 0.0, sd2_plain = 0.0, sd2_corr = 0.0;
  const int seeds = 40;
  for (int s = 0; s < seeds; ++s) {
    auto pts = cap_points(c, 5.0, dvec3(0, 0, 1), 60.0, 1500, 0.02, 300 + s);
    std::mt19937 rng(900 + s);
    std::normal_distribution<double> g(0.0, 0.2);
    std::map<std::array<long, 3>, double> offset;
    for (auto& p : pts) {
      const std::array<long, 3> k = {std::lround(std::floor(p.x / cell)), std::lround(std::floor(p.y / cell)),
                                     std::lround(std::floor(p.z / cell))};
      if (!offset.count(k)) offset[k] = g(rng);
      p += offset[k] * glm::normalize(p - c);
    }
    SphereFitOptions o;
    o.loss.kind = LossKind::none;
    const SphereFitResult plain = fit_sphere(pts, o);
    o.correlation_length_mm = cell;
    const SphereFitResult corr = fit_sphere(pts, o);
    ASSERT_TRUE(plain.identifiable() && corr.identifiable()) << corr.estimate.reason;
    EXPECT_EQ(corr.centre(), plain.centre());  // the covariance changes, not the fit
    EXPECT_GT(corr.clusters, 20);
    err2 += glm::dot(corr.centre() - c, corr.centre() - c);
    sd2_plain += plain.estimate.sd_mm() * plain.estimate.sd_mm();
    sd2_corr += corr.estimate.sd_mm() * corr.estimate.sd_mm();
  }
  const double ratio_plain = std::sqrt(err2 / sd2_plain), ratio_corr = std::sqrt(err2 / sd2_corr);
  EXPECT_GT(ratio_plain, 3.0);  // independent points: the sd understates the error
  EXPECT_GT(ratio_corr, 0.3);
  EXPECT_LT(ratio_corr, 2.0);
  std::printf("sphere correlated noise: rms error / rms sd = %.2f as independent, %.2f with clusters\n", ratio_plain,
              ratio_corr);
}

TEST(SphereFit, RobustLossIgnoresStrayPoints) {
  const dvec3 c(3.0, 4.0, 5.0);
  auto pts = cap_points(c, 6.0, dvec3(0, 1, 0), 70.0, 1000, 0.1, 7);
  // 10 % strays: a neighbouring bone 1-7 mm outside the head (default Cauchy loss, 0.5 mm).
  const auto strays = cap_points(c, 10.0, dvec3(0, 1, 0.2), 20.0, 100, 1.0, 8);
  pts.insert(pts.end(), strays.begin(), strays.end());
  SphereFitOptions least_squares;
  least_squares.loss.kind = LossKind::none;
  const double e_ls = glm::length(fit_sphere(pts, least_squares).centre() - c);
  const SphereFitResult robust = fit_sphere(pts);
  ASSERT_TRUE(robust.identifiable());
  EXPECT_LT(glm::length(robust.centre() - c), 0.1);
  EXPECT_GT(e_ls, 10.0 * glm::length(robust.centre() - c));
  EXPECT_NEAR(robust.inliers, 1000, 30);
}

TEST(SphereFit, RejectsDegeneratePatchesWithTheReason) {
  SphereFitOptions o;
  o.joint = "hip_right";
  const dvec3 c(0.0);
  const auto few = fit_sphere(cap_points(c, 5.0, dvec3(0, 0, 1), 60.0, 10, 0.05, 1), o);
  EXPECT_FALSE(few.identifiable());
  EXPECT_NE(few.estimate.reason.find("10 points"), std::string::npos) << few.estimate.reason;

  std::vector<dvec3> plane;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) plane.push_back(dvec3(i * 0.5, j * 0.5, 3.0));
  const auto flat = fit_sphere(plane, o);
  EXPECT_FALSE(flat.identifiable());
  EXPECT_NE(flat.estimate.reason.find("coplanar"), std::string::npos) << flat.estimate.reason;

  std::vector<dvec3> line;
  for (int i = 0; i < 50; ++i) line.push_back(dvec3(i, 2.0 * i, 0.0));
  EXPECT_NE(fit_sphere(line, o).estimate.reason.find("collinear"), std::string::npos);

  // A 6 deg cap of a 5 mm sphere with 0.05 mm noise: nearly flat.
  const auto cap = fit_sphere(cap_points(c, 5.0, dvec3(0, 0, 1), 6.0, 500, 0.05, 3), o);
  EXPECT_FALSE(cap.identifiable());
  EXPECT_NE(cap.estimate.reason.find("too flat"), std::string::npos) << cap.estimate.reason;
  try {
    cap.estimate.throw_if_unidentifiable();
    FAIL() << "no exception";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("hip_right"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sphere"), std::string::npos) << e.what();
  }
  o.min_points = 2;
  EXPECT_THROW(fit_sphere(plane, o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::rig
