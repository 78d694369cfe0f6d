// Primitive signed distances against distances known in closed form, and their analytic volumes.
#include "phantom/sdf.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"

using namespace ivorybill::phantom;
using glm::dvec3;

TEST(Sdf, SphereDistances) {
  const Primitive s = make_sphere(dvec3(1, 2, 3), 2.0);
  EXPECT_NEAR(signed_distance(s, dvec3(1, 2, 3)), -2.0, 1e-12);
  EXPECT_NEAR(signed_distance(s, dvec3(4, 2, 3)), 1.0, 1e-12);
  EXPECT_NEAR(signed_distance(s, dvec3(1, 2, 4)), -1.0, 1e-12);
}

TEST(Sdf, CapsuleDistances) {
  const Primitive c = make_capsule(dvec3(0, 0, 0), dvec3(10, 0, 0), 1.0);
  EXPECT_NEAR(signed_distance(c, dvec3(5, 3, 0)), 2.0, 1e-12);   // beside the segment
  EXPECT_NEAR(signed_distance(c, dvec3(13, 0, 4)), 4.0, 1e-12);  // past the end: |(3,0,4)| - 1
  EXPECT_NEAR(signed_distance(c, dvec3(5, 0, 0.25)), -0.75, 1e-12);
}

TEST(Sdf, RoundConeMatchesTangentGeometry) {
  // Cone between spheres r=2 at 0 and r=1 at (10,0,0): the lateral surface is tangent to both spheres;
  // the distance from a far lateral point equals its distance to the tangent line minus nothing.
  const Primitive c = make_round_cone(dvec3(0, 0, 0), dvec3(10, 0, 0), 2.0, 1.0);
  const double s = 0.1;  // sin of the half angle (r1 - r2) / l
  const double cs = std::sqrt(1 - s * s);
  // Outward normal of the lateral surface (s, cs), tilted toward the narrow end; tangent point a + 2 n.
  const dvec3 n(s, cs, 0), t = 2.0 * n;
  EXPECT_NEAR(signed_distance(c, t + 3.0 * n), 3.0, 1e-9);
  EXPECT_NEAR(signed_distance(c, t - 0.5 * n), -0.5, 1e-9);
  EXPECT_NEAR(signed_distance(c, dvec3(-5, 0, 0)), 3.0, 1e-12);   // behind sphere a
  EXPECT_NEAR(signed_distance(c, dvec3(14, 0, 0)), 3.0, 1e-12);   // beyond sphere b
  // One sphere inside the other: the bigger sphere.
  const Primitive e = make_round_cone(dvec3(0, 0, 0), dvec3(0.5, 0, 0), 3.0, 1.0);
  EXPECT_NEAR(signed_distance(e, dvec3(0, 5, 0)), 2.0, 1e-12);
}

TEST(Sdf, RoundBoxDistances) {
  const double c = std::cos(0.3), s = std::sin(0.3);
  const glm::dmat3 axes(dvec3(c, s, 0), dvec3(-s, c, 0), dvec3(0, 0, 1));
  const Primitive b = make_round_box(dvec3(1, 1, 1), axes, dvec3(2, 1, 0.5), 0.25);
  EXPECT_NEAR(signed_distance(b, dvec3(1, 1, 1) + 4.0 * axes[0]), 4.0 - 2.25, 1e-12);
  EXPECT_NEAR(signed_distance(b, dvec3(1, 1, 1) + 0.6 * axes[2]), 0.6 - 0.75, 1e-12);
  // Corner region: distance to the inner corner minus the rounding.
  const dvec3 corner = dvec3(1, 1, 1) + axes * dvec3(2, 1, 0.5);
  EXPECT_NEAR(signed_distance(b, corner + axes * dvec3(1, 1, 1)), std::sqrt(3.0) - 0.25, 1e-12);
}

TEST(Sdf, RoundTriangleDistances) {
  const Primitive t = make_round_triangle(dvec3(0, 0, 0), dvec3(4, 0, 0), dvec3(0, 4, 0), 0.2);
  EXPECT_NEAR(signed_distance(t, dvec3(1, 1, 3)), 2.8, 1e-12);        // above the face
  EXPECT_NEAR(signed_distance(t, dvec3(1, 1, 0.1)), -0.1, 1e-12);     // inside the sheet
  EXPECT_NEAR(signed_distance(t, dvec3(2, -3, 0)), 2.8, 1e-12);       // beside an edge
  EXPECT_NEAR(signed_distance(t, dvec3(-3, -4, 0)), 4.8, 1e-12);      // beyond a corner
  EXPECT_NEAR(signed_distance(t, dvec3(3, 3, 0)), std::sqrt(2.0) - 0.2, 1e-12);  // beyond the hypotenuse
}

TEST(Sdf, BoundsContainTheSolid) {
  const Primitive prims[] = {make_sphere(dvec3(1, 0, 0), 1.0),
                             make_round_cone(dvec3(0, 0, 0), dvec3(3, 4, 0), 1.0, 0.5),
                             make_round_box(dvec3(0, 0, 0), glm::dmat3(1.0), dvec3(1, 2, 3), 0.5),
                             make_round_triangle(dvec3(0, 0, 0), dvec3(1, 0, 0), dvec3(0, 1, 1), 0.1)};
  for (const auto& p : prims) {
    const Aabb b = bounds(p);
    // Points just outside each face of the box are outside the solid.
    const dvec3 c = 0.5 * (b.lo + b.hi);
    for (int axis = 0; axis < 3; ++axis) {
      dvec3 lo = c, hi = c;
      lo[axis] = b.lo[axis] - 1e-9;
      hi[axis] = b.hi[axis] + 1e-9;
      EXPECT_GT(signed_distance(p, lo), 0.0);
      EXPECT_GT(signed_distance(p, hi), 0.0);
    }
  }
}

// Analytic volumes against a stratified (jittered) Monte-Carlo count: a plain lattice count aliases on
// thin sheets whose plane has a rational normal, the jitter removes that bias.
TEST(Sdf, AnalyticVolumesMatchGridCounts) {
  const Primitive prims[] = {make_round_cone(dvec3(0, 0, 0), dvec3(3, 1, 0), 1.5, 0.7),
                             make_round_box(dvec3(0, 0, 0), glm::dmat3(1.0), dvec3(1, 0.7, 0.4), 0.3),
                             make_round_triangle(dvec3(0, 0, 0), dvec3(3, 0, 0), dvec3(0, 2, 1), 0.3)};
  for (const auto& p : prims) {
    const Aabb b = bounds(p);
    const double h = 0.02;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    long long count = 0;
    for (double z = b.lo.z; z < b.hi.z; z += h)
      for (double y = b.lo.y; y < b.hi.y; y += h)
        for (double x = b.lo.x; x < b.hi.x; x += h)
          count += signed_distance(p, dvec3(x + h * u(rng), y + h * u(rng), z + h * u(rng))) < 0.0;
    EXPECT_NEAR(count * h * h * h, analytic_volume(p), 0.003 * analytic_volume(p)) << to_string(p.type);
  }
}

TEST(Sdf, JsonRoundTrip) {
  const Primitive p = make_round_cone(dvec3(1, 2, 3), dvec3(4, 5, 6), 1.5, 0.5);
  const Primitive q = primitive_from_json(to_json(p), "p");
  EXPECT_EQ(q.type, PrimitiveType::round_cone);
  EXPECT_DOUBLE_EQ(signed_distance(p, dvec3(3, 3, 3)), signed_distance(q, dvec3(3, 3, 3)));
  nlohmann::json bad = to_json(p);
  bad.erase("radius_b");
  EXPECT_THROW(primitive_from_json(bad, "parts[3].primitives[0]"), ivorybill::InvalidInputError);
  bad = to_json(p);
  bad["type"] = "torus";
  EXPECT_THROW(primitive_from_json(bad, "p"), ivorybill::InvalidInputError);
}
