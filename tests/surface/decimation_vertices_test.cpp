// Decimation to a target vertex count.
#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/decimation.h"
#include "surface/mesh_metrics.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

TEST(DecimationVertices, ReachesTargetWithinTolerance) {
  // Two closed spheres (40962 + 10242 vertices) to several targets: each within 1 %.
  const TriMesh m = testing::concatenate(testing::icosphere({{0, 0, 0}, 20.0}, 6), testing::icosphere({{50, 0, 0}, 5.0}, 5));
  for (std::int64_t target : {20000, 5000, 1000}) {
    DecimationOptions o;
    o.target_vertices = target;
    const DecimationResult r = decimate(m, o);
    EXPECT_NEAR(static_cast<double>(r.vertices_after), static_cast<double>(target), 0.01 * target) << target;
    EXPECT_EQ(r.vertices_after, static_cast<std::int64_t>(r.mesh.vertex_count()));
    EXPECT_EQ(r.target_vertices, target);
    EXPECT_EQ(r.vertices_before, static_cast<std::int64_t>(m.vertex_count()));
    const MeshMetrics mm = compute_mesh_metrics(r.mesh);
    EXPECT_TRUE(mm.closed);
    EXPECT_EQ(mm.components, 2);
    EXPECT_LE(r.passes, 9);
  }
}

TEST(DecimationVertices, OptionsAndLimits) {
  DecimationOptions o;
  o.target_vertices = 100;
  o.reduction = 0.5;
  EXPECT_THROW(decimate(testing::icosphere({{0, 0, 0}, 1.0}, 3), o), ConfigError);
  o.reduction = 0.0;
  o.target_vertices = 3;
  EXPECT_THROW(decimate(testing::icosphere({{0, 0, 0}, 1.0}, 3), o), ConfigError);
  o.target_vertices = 100000;  // more than the 642 vertices there are
  EXPECT_THROW(decimate(testing::icosphere({{0, 0, 0}, 1.0}, 3), o), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::surface
