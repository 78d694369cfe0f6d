// Hinge axes from synthetic condyles of known axis: a partial cylinder (trochlea) and a ring (circle
// model); accuracy, sd consistency over seeds, timing and rejection of degenerate patches.
#include "rig/hinge_fit.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr double pi = 3.14159265358979323846;

// Points on the cylinder (axis point x0, direction d, radius r) over `arc_deg` of angle and `length` mm,
// moved radially by N(0, sigma).
std::vector<dvec3> condyle(const dvec3& x0, const dvec3& dir, double r, double arc_deg, double length, int n,
                           double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, sigma);
  const dvec3 d = glm::normalize(dir);
  const dvec3 e1 = glm::normalize(glm::cross(d, dvec3(0.3, 1, 0.2))), e2 = glm::cross(d, e1);
  std::vector<dvec3> pts;
  for (int i = 0; i < n; ++i) {
    const double a = arc_deg * pi / 180.0 * u(rng), t = length * (u(rng) - 0.5);
    pts.push_back(x0 + t * d + (r + g(rng)) * (std::cos(a) * e1 + std::sin(a) * e2));
  }
  return pts;
}

double angle_deg(const dvec3& a, const dvec3& b) {
  return std::acos(std::min(1.0, std::abs(glm::dot(glm::normalize(a), glm::normalize(b))))) * 180.0 / pi;
}
double line_distance(const dvec3& p, const dvec3& x0, const dvec3& d) { return glm::length(glm::cross(p - x0, d)); }

TEST(HingeFit, RecoversTheAxisOfAPartialCylinder) {
  const dvec3 x0(40.0, -12.0, 95.0), d = glm::normalize(dvec3(0.2, 1.0, -0.4));
  const auto pts = condyle(x0, d, 3.0, 200.0, 8.0, 2500, 0.08, 3);
  HingeFitOptions o;
  o.joint = "elbow_left";
  const HingeFitResult r = fit_hinge(pts, o);
  ASSERT_TRUE(r.identifiable) << r.reason;
  EXPECT_LT(angle_deg(r.axis, d), 0.5);
  EXPECT_LT(line_distance(r.point, x0, d), 0.03);
  EXPECT_NEAR(r.radius_mm, 3.0, 0.02);
  EXPECT_NEAR(r.arc_deg, 200.0, 3.0);
  EXPECT_NEAR(r.axial_extent_mm, 7.2, 0.3);
  EXPECT_NEAR(r.rms_residual_mm, 0.08, 0.01);
  EXPECT_LT(angle_deg(r.axis, d), 4.0 * r.axis_sd_deg);
  // A guard against a hang or an accidental O(n^2), not a benchmark: measured 3-23 ms, so 500 ms (over 20x) leaves
  // room for a loaded shared machine.
  EXPECT_LT(r.solve_ms, ivorybill::testing::time_limit(500.0));
  std::printf(
      "hinge (cylinder) fit: 2500 points, %.2f ms, axis error %.3f deg (sd %.3f), point error "
      "%.4f mm (sd %.4f)\n",
      r.solve_ms, angle_deg(r.axis, d), r.axis_sd_deg, line_distance(r.point, x0, d), r.point_sd_mm);
}

TEST(HingeFit, AxisSdMatchesTheErrorOverSeeds) {
  const dvec3 x0(0.0), d(0.0, 0.0, 1.0);
  double e2 = 0.0, s2 = 0.0;
  const int seeds = 30;
  for (int s = 0; s < seeds; ++s) {
    const HingeFitResult r = fit_hinge(condyle(x0, d, 2.5, 150.0, 6.0, 500, 0.15, 50 + s));
    ASSERT_TRUE(r.identifiable) << r.reason;
    e2 += std::pow(angle_deg(r.axis, d), 2);
    s2 += r.axis_sd_deg * r.axis_sd_deg;
  }
  const double ratio = std::sqrt(e2 / seeds) / std::sqrt(s2 / seeds);
  EXPECT_GT(ratio, 0.3);
  EXPECT_LT(ratio, 3.0);
  std::printf("hinge sd check: rms axis error / rms axis sd = %.2f\n", ratio);
}

TEST(HingeFit, CircleModelFitsARing) {
  const dvec3 c(5.0, 6.0, 7.0), n = glm::normalize(dvec3(1.0, -1.0, 0.5));
  const auto pts = condyle(c, n, 4.0, 240.0, 0.0, 1000, 0.05, 9);
  HingeFitOptions o;
  o.joint = "wrist_left";
  o.model = HingeModel::circle;
  const HingeFitResult r = fit_hinge(pts, o);
  ASSERT_TRUE(r.identifiable) << r.reason;
  EXPECT_LT(angle_deg(r.axis, n), 0.5);
  EXPECT_LT(glm::length(r.point - c), 0.02);
  EXPECT_NEAR(r.radius_mm, 4.0, 0.02);
  const CentreEstimate e = r.centre_estimate();
  EXPECT_TRUE(e.identifiable);
  EXPECT_LT(e.sd_mm(), 0.02);
  // The same ring defines no cylinder axis (tilting it changes the residuals only to second order).
  o.model = HingeModel::cylinder;
  const HingeFitResult cyl = fit_hinge(pts, o);
  EXPECT_FALSE(cyl.identifiable);
  EXPECT_NE(cyl.reason.find("circle model"), std::string::npos) << cyl.reason;
  std::printf("ring as a cylinder: %s\n", cyl.reason.c_str());
}

TEST(HingeFit, RejectsDegenerateInputsWithTheReason) {
  HingeFitOptions o;
  o.joint = "elbow_right";
  const auto narrow = fit_hinge(condyle(dvec3(0.0), dvec3(0, 0, 1), 3.0, 15.0, 8.0, 800, 0.05, 4), o);
  EXPECT_FALSE(narrow.identifiable);
  EXPECT_FALSE(narrow.reason.empty());
  std::printf("narrow strip: %s\n", narrow.reason.c_str());
  const auto few = fit_hinge(condyle(dvec3(0.0), dvec3(0, 0, 1), 3.0, 180.0, 8.0, 8, 0.05, 4), o);
  EXPECT_NE(few.reason.find("8 points"), std::string::npos) << few.reason;
  std::vector<dvec3> line;
  for (int i = 0; i < 40; ++i) line.push_back(dvec3(i, i, i));
  EXPECT_NE(fit_hinge(line, o).reason.find("collinear"), std::string::npos);
  try {
    few.throw_if_unidentifiable();
    FAIL();
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("elbow_right: hinge axis"), std::string::npos) << e.what();
  }
  EXPECT_THROW(hinge_model_from_string("ball"), ConfigError);
}

}  // namespace
}  // namespace ivorybill::rig
