#include "surface/smoothing.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface/surface_distance.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

using testing::pi;

// A sphere with radial noise of ±0.3 mm on every vertex: smoothing must take most of it away and, with
// preserve_volume, keep the enclosed volume within 0.1 %.
TEST(Smoothing, RemovesNoiseAndKeepsVolume) {
  const testing::Sphere sphere{{1.0, 2.0, -3.0}, 20.0};
  TriMesh noisy = testing::icosphere(sphere, 5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.3, 0.3);
  for (auto& p : noisy.vertices) p = sphere.centre + (glm::length(p - sphere.centre) + noise(rng)) * glm::normalize(p - sphere.centre);
  auto sdf = [&](const glm::dvec3& p) { return testing::spheres_sdf({sphere}, p); };
  const double before_mean = distance_to_sdf(noisy, sdf, 1.0).mean_mm;
  const double v0 = mesh_signed_volume_mm3(noisy);

  const TriMesh smooth = smooth_mesh(noisy, {});
  EXPECT_EQ(smooth.triangles, noisy.triangles);
  EXPECT_NEAR(mesh_signed_volume_mm3(smooth), v0, 1e-3 * v0);
  EXPECT_LT(distance_to_sdf(smooth, sdf, 1.0).mean_mm, 0.35 * before_mean);

  SmoothingOptions loose;
  loose.preserve_volume = false;
  const double v_loose = mesh_signed_volume_mm3(smooth_mesh(noisy, loose));
  // Windowed sinc shrinks little even without the rescale (Taubin 1996): within 1 % here.
  EXPECT_NEAR(v_loose, v0, 1e-2 * v0);
}

TEST(Smoothing, IsosurfaceOfSphereKeepsVolumeAndShape) {
  const testing::Sphere sphere = testing::unit_test_sphere();
  const TriMesh mesh = extract_isosurface(testing::sphere_volume(testing::sphere_geometry(), {sphere}), {});
  const TriMesh smooth = smooth_mesh(mesh, {});
  const double v = 4.0 / 3.0 * pi * 8000.0;
  EXPECT_NEAR(mesh_signed_volume_mm3(smooth), v, 0.01 * v);
  const auto d = distance_to_sdf(smooth, [&](const glm::dvec3& p) { return testing::spheres_sdf({sphere}, p); }, 1.0);
  EXPECT_LT(d.mean_voxels, 0.05);
}

TEST(Smoothing, PerComponentVolumes) {
  // A big and a small sphere: each keeps its own volume (a global factor would not).
  const TriMesh a = testing::icosphere({{0, 0, 0}, 20.0}, 4), b = testing::icosphere({{50, 0, 0}, 3.0}, 2);
  const TriMesh both = testing::concatenate(a, b);
  SmoothingOptions options;
  options.passband = 0.01;
  const TriMesh smooth = smooth_mesh(both, options);
  const TriMesh sa{{smooth.vertices.begin(), smooth.vertices.begin() + a.vertices.size()}, a.triangles};
  TriMesh sb;
  sb.vertices.assign(smooth.vertices.begin() + a.vertices.size(), smooth.vertices.end());
  sb.triangles = b.triangles;
  EXPECT_NEAR(mesh_signed_volume_mm3(sa), mesh_signed_volume_mm3(a), 1e-6 * mesh_signed_volume_mm3(a));
  EXPECT_NEAR(mesh_signed_volume_mm3(sb), mesh_signed_volume_mm3(b), 1e-6 * mesh_signed_volume_mm3(b));
}

TEST(Smoothing, BadOptions) {
  SmoothingOptions options;
  options.passband = 0.0;
  EXPECT_THROW(smooth_mesh(testing::cube_mesh(), options), ConfigError);
  options = {};
  options.iterations = 0;
  EXPECT_FALSE(options.validate().empty());
}

}  // namespace
}  // namespace ivorybill::surface
