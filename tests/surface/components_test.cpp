#include "surface/components.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "surface/mesh_metrics.h"
#include "surface_fixtures.h"

namespace ivorybill::surface {
namespace {

// A hollow bone (outer sphere r 10 with an inward-facing cavity wall r 6), a second bone (r 5) and a speck.
TriMesh bones() {
  TriMesh m = testing::icosphere({{0, 0, 0}, 10.0}, 3);
  m = testing::concatenate(m, testing::flipped(testing::icosphere({{0, 0, 0}, 6.0}, 3)));
  m = testing::concatenate(m, testing::icosphere({{30, 0, 0}, 5.0}, 3));
  return testing::concatenate(m, testing::icosphere({{0, 30, 0}, 0.3}, 1));
}

TEST(Components, LabelsWithSignedVolumesLargestFirst) {
  const ComponentLabels labels = label_components(bones());
  ASSERT_EQ(labels.components.size(), 4u);
  EXPECT_GT(labels.components[0].enclosed_volume_mm3, 4000.0);  // ~ 4/3 pi 1000
  EXPECT_LT(labels.components[1].enclosed_volume_mm3, -800.0);  // cavity, ~ -4/3 pi 216
  EXPECT_GT(labels.components[2].enclosed_volume_mm3, 400.0);
  EXPECT_LT(labels.components[3].enclosed_volume_mm3, 1.0);
  const auto parts = split_components(bones());
  ASSERT_EQ(parts.size(), 4u);
  EXPECT_EQ(compute_mesh_metrics(parts[2]).components, 1);
  EXPECT_EQ(parts[0].vertices.size(), static_cast<std::size_t>(labels.components[0].vertices));
}

TEST(Components, FilterDropsCavitiesAndSpecks) {
  ComponentFilter filter;
  filter.drop_negative_volume = true;
  filter.min_volume_mm3 = 1.0;
  const ComponentFilterResult r = filter_components(bones(), filter);
  EXPECT_EQ(r.components_before, 4);
  EXPECT_EQ(r.components_kept, 2);
  EXPECT_EQ(compute_mesh_metrics(r.mesh).components, 2);
  EXPECT_GT(r.dropped_volume_mm3, 800.0);

  filter = {};
  filter.keep_largest = 1;
  EXPECT_EQ(filter_components(bones(), filter).components_kept, 1);
}

TEST(Components, DroppingEverythingIsAnError) {
  ComponentFilter filter;
  filter.min_volume_mm3 = 1e9;
  EXPECT_THROW(filter_components(bones(), filter), InvalidInputError);
  filter.min_volume_mm3 = -1;
  EXPECT_THROW(filter_components(bones(), filter), ConfigError);
}

}  // namespace
}  // namespace ivorybill::surface
