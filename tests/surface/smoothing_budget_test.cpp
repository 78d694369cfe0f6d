// Volume-true smoothing: the volume budget, both corrections, and the refusal when the budget cannot be met.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/mesh_metrics.h"
#include "surface/smoothing.h"
#include "surface/surface_distance.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

TriMesh noisy_sphere(const testing::Sphere& s, int levels, double noise_mm, unsigned seed) {
  TriMesh m = testing::icosphere(s, levels);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-noise_mm, noise_mm);
  for (auto& p : m.vertices) p = s.centre + (glm::length(p - s.centre) + noise(rng)) * glm::normalize(p - s.centre);
  return m;
}

// A noisy sphere of radius 20 mm (exact volume 4/3 pi R^3 = 33510 mm^3): smoothed within the default 0.5 %
// budget, the volume is that before smoothing to 1e-6 and within 0.5 % of the true sphere's.
TEST(SmoothingBudget, NoisySphereKeepsItsVolume) {
  const testing::Sphere sphere{{1.0, 2.0, -3.0}, 20.0};
  const TriMesh noisy = noisy_sphere(sphere, 5, 0.3, 7);
  for (auto correction : {SmoothingOptions::Correction::normal_offset, SmoothingOptions::Correction::rescale}) {
    SmoothingOptions o;
    o.correction = correction;
    const SmoothingResult r = smooth_mesh_within_budget(noisy, o);
    EXPECT_TRUE(r.within_budget);
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.corrected_components, 1);
    EXPECT_NEAR(r.relative_change, 0.0, 1e-6);
    EXPECT_NEAR(mesh_signed_volume_mm3(r.mesh), r.volume_before_mm3, 1e-6 * r.volume_before_mm3);
    const double truth = 4.0 / 3.0 * M_PI * std::pow(sphere.radius, 3);
    EXPECT_NEAR(r.volume_after_mm3, truth, 0.005 * truth);
    // And the noise is gone: distances to the true sphere well under the 0.3 mm noise.
    const auto d = distance_to_sdf(r.mesh, [&](const glm::dvec3& p) { return testing::spheres_sdf({sphere}, p); }, 1.0);
    EXPECT_LT(d.mean_mm, 0.08);
  }
}

// Without correction the filter shrinks a coarse, strongly smoothed sphere by more than 0.5 %: the
// budgeted call refuses and says by how much.
TEST(SmoothingBudget, RefusesWhenUncorrectedChangeExceedsBudget) {
  const TriMesh noisy = noisy_sphere({{0, 0, 0}, 10.0}, 3, 0.5, 3);
  SmoothingOptions o;
  o.preserve_volume = false;
  o.passband = 0.01;
  o.iterations = 50;
  const SmoothingResult measured = smooth_mesh_measured(noisy, o);
  ASSERT_GT(std::abs(measured.relative_change), o.volume_budget);
  EXPECT_FALSE(measured.within_budget);
  try {
    (void)smooth_mesh_within_budget(noisy, o);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("budget of 0.500 %"), std::string::npos) << e.what();
  }
  o.preserve_volume = true;
  EXPECT_NO_THROW(smooth_mesh_within_budget(noisy, o));
}

// A thin rod (a "bone") and a big sphere: each component keeps its own volume; the normal offset keeps the
// rod's length (its extent along the axis) where the rescale lengthens it.
TEST(SmoothingBudget, NormalOffsetKeepsThinComponentLength) {
  // Rod: a sphere of radius 1 stretched 15x along x, i.e. an ellipsoid 30 mm long and 2 mm thick.
  TriMesh rod = noisy_sphere({{0, 0, 0}, 1.0}, 4, 0.05, 11);
  for (auto& p : rod.vertices) p.x *= 15.0, p.y += 0.0;
  const TriMesh ball = noisy_sphere({{60, 0, 0}, 15.0}, 4, 0.3, 5);
  const TriMesh m = testing::concatenate(rod, ball);
  auto rod_length = [&](const TriMesh& mesh) {
    double lo = 1e9, hi = -1e9;
    for (std::size_t i = 0; i < rod.vertices.size(); ++i) lo = std::min(lo, mesh.vertices[i].x), hi = std::max(hi, mesh.vertices[i].x);
    return hi - lo;
  };
  SmoothingOptions o;
  o.passband = 0.05;
  const SmoothingResult offset = smooth_mesh_within_budget(m, o);
  o.correction = SmoothingOptions::Correction::rescale;
  const SmoothingResult rescale = smooth_mesh_within_budget(m, o);
  EXPECT_EQ(offset.components, 2);
  EXPECT_EQ(offset.corrected_components, 2);
  EXPECT_LT(offset.max_component_relative_change, 1e-6);
  EXPECT_LT(rescale.max_component_relative_change, 1e-6);
  o.preserve_volume = false;
  const double uncorrected = rod_length(smooth_mesh(m, o));
  // The rescale spreads the rod's volume loss over its length too; the offset restores girth only.
  EXPECT_LT(std::abs(rod_length(offset.mesh) - uncorrected), std::abs(rod_length(rescale.mesh) - uncorrected));
}

TEST(SmoothingBudget, BadBudget) {
  SmoothingOptions o;
  o.volume_budget = -0.001;
  EXPECT_THROW(smooth_mesh_within_budget(testing::cube_mesh(), o), ConfigError);
  o.volume_budget = 1.5;
  EXPECT_THROW(smooth_mesh_within_budget(testing::cube_mesh(), o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
