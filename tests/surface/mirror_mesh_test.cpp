// Mirroring one side of a closed mesh onto the other: closed, manifold, outward, of known volume.
#include "surface/mirror_mesh.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/mesh_metrics.h"
#include "surface/mesh_distance.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

using testing::pi;

void expect_closed_manifold(const TriMesh& m) {
  const auto mm = compute_mesh_metrics(m);
  EXPECT_TRUE(mm.closed) << mm.boundary_edges << " boundary edges";
  EXPECT_TRUE(mm.edge_manifold);
  EXPECT_TRUE(mm.vertex_manifold);
  EXPECT_TRUE(mm.consistently_oriented);
  EXPECT_EQ(mm.degenerate_triangles, 0);
}

TEST(MirrorMesh, ReflectKeepsVolumeAndOrientation) {
  const TriMesh s = testing::icosphere({{5.0, 1.0, -2.0}, 8.0}, 3);
  const TriMesh r = reflect_mesh(s, Plane{glm::normalize(glm::dvec3(1.0, 1.0, 0.0)), {0.0, 0.0, 0.0}});
  EXPECT_NEAR(mesh_signed_volume_mm3(r), mesh_signed_volume_mm3(s), 1e-9 * mesh_signed_volume_mm3(s));
  EXPECT_GT(mesh_signed_volume_mm3(r), 0.0);
}

// A sphere of radius 10 centred 3 mm on the kept side of the plane: the result is the kept cap (height
// 13 mm) and its mirror, volume 2 * pi h^2 (3r - h) / 3.
TEST(MirrorMesh, OffsetSphereGivesClosedShapeOfKnownVolume) {
  const double r = 10.0, c = 3.0, h = r + c;
  const double expected = 2.0 * pi * h * h * (3.0 * r - h) / 3.0;
  const TriMesh sphere = testing::icosphere({{c, 0.0, 0.0}, r}, 5);
  // A tilted plane through the origin, the sphere centre moved to stay 3 mm from it.
  const Plane plane{glm::normalize(glm::dvec3(1.0, 0.2, -0.1)), {0.0, 0.0, 0.0}};
  TriMesh placed = sphere;
  for (auto& v : placed.vertices) v = v - glm::dvec3(c, 0.0, 0.0) + c * plane.normal;
  const TriMesh m = mirror_half(placed, plane, KeepSide::positive);
  expect_closed_manifold(m);
  EXPECT_NEAR(mesh_signed_volume_mm3(m), expected, 0.003 * expected);
  // Exactly symmetric: the mesh is its own mirror image.
  const auto d = symmetric_mesh_distance(m, reflect_mesh(m, plane), {});
  EXPECT_LT(d.hausdorff_mm, 1e-9);
  // Keeping the other side: the small cap (height 7 mm) and its mirror.
  const TriMesh small = mirror_half(placed, plane, KeepSide::negative);
  expect_closed_manifold(small);
  const double hs = r - c;
  EXPECT_NEAR(mesh_signed_volume_mm3(small), 2.0 * pi * hs * hs * (3.0 * r - hs) / 3.0, 0.005 * 2.0 * pi * hs * hs * (3.0 * r - hs) / 3.0);
}

// A pair of half-spheres: a sphere cut exactly through its centre keeps a hemisphere, mirrored back to
// the whole sphere; a second sphere entirely on the dropped side disappears, one entirely on the kept
// side is doubled.
TEST(MirrorMesh, HemispherePairAndWholeComponents) {
  const TriMesh centred = testing::icosphere({{0.0, 0.0, 0.0}, 10.0}, 5);  // vertices on x = 0 are snapped
  const TriMesh kept = testing::icosphere({{30.0, 0.0, 0.0}, 5.0}, 4);
  const TriMesh dropped = testing::icosphere({{-30.0, 4.0, 0.0}, 6.0}, 4);
  const TriMesh all = testing::concatenate(testing::concatenate(centred, kept), dropped);
  const Plane plane{{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  const TriMesh m = mirror_half(all, plane, KeepSide::positive);
  expect_closed_manifold(m);
  const auto mm = compute_mesh_metrics(m);
  EXPECT_EQ(mm.components, 3);
  const double v_expected =
      mesh_signed_volume_mm3(centred) + 2.0 * mesh_signed_volume_mm3(kept);
  EXPECT_NEAR(mesh_signed_volume_mm3(m), v_expected, 1e-6 * v_expected);
  EXPECT_NEAR(mesh_signed_volume_mm3(m), 4.0 / 3.0 * pi * (1000.0 + 2.0 * 125.0), 0.003 * 4.0 / 3.0 * pi * 1250.0);
}

TEST(MirrorMesh, Errors) {
  const TriMesh s = testing::icosphere({{0.0, 0.0, 0.0}, 1.0}, 2);
  EXPECT_THROW(mirror_half(TriMesh{}, Plane{}, KeepSide::positive), InvalidInputError);
  EXPECT_THROW(mirror_half(s, Plane{{1.0, 0.0, 0.0}, {5.0, 0.0, 0.0}}, KeepSide::positive), InvalidInputError);
  MirrorHalfOptions o;
  o.snap_mm = -1.0;
  EXPECT_THROW(mirror_half(s, Plane{}, KeepSide::positive, o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
