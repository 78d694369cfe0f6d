// The vertebral column's partition on columns built in code: a tilted neck, a thicker thorax and a wide
// synsacrum plate in one piece, on anisotropic voxels like the sample phantom's.
#include "rig/vertebral_column.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

double segment_distance(const dvec3& p, const dvec3& a, const dvec3& b) {
  const dvec3 ab = b - a;
  const double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

// Label 1 where inside(p), on 1 x 1 x 1.5 mm voxels covering x, y in [-15, 25], z in [-45, 65] mm.
LabelMap make_column(const std::function<bool(const dvec3&)>& inside) {
  LabelMap m;
  m.geometry.dims = {41, 41, 74};
  m.geometry.spacing = dvec3(1.0, 1.0, 1.5);
  m.geometry.origin = dvec3(-15.0, -15.0, -45.0);
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < m.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < m.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < m.geometry.dims[0]; ++i)
        if (inside(m.geometry.index_to_physical(dvec3(i, j, k)))) m.at(i, j, k) = 1;
  return m;
}

// Neck (radius 2) from (0, 15, 60) to (0, 0, 20), 42.7 mm; thorax (radius 3.2) to (0, 0, -20); synsacrum plate
// 20 mm wide along x from z = -20 to -40.
const dvec3 kHead(0, 15, 60), kNeckBase(0, 0, 20), kThoraxEnd(0, 0, -20);
bool bird_column(const dvec3& p) {
  return segment_distance(p, kHead, kNeckBase) <= 2.0 || segment_distance(p, kNeckBase, kThoraxEnd) <= 3.2 ||
         (std::abs(p.x) <= 10.0 && std::abs(p.y) <= 1.5 && p.z <= -20.0 && p.z >= -40.0);
}

TEST(VertebralColumn, LevelsFollowTheCentrelineFromTheAnteriorTip) {
  const ColumnLevels lv = column_levels(make_column(bird_column), 1, dvec3(0, 0, 1), dvec3(1, 0, 0));
  EXPECT_NEAR(lv.step_mm, std::cbrt(1.5), 1e-12);
  ASSERT_GT(lv.voxels.size(), 60u);
  // Halfway down the neck (arc ~21 mm from the tip), the level's centroid lies on the neck's axis.
  const std::size_t mid = static_cast<std::size_t>(21.0 / lv.step_mm);
  ASSERT_GT(lv.voxels[mid], 0);
  EXPECT_LT(segment_distance(lv.centre[mid], kHead, kNeckBase), 0.75);  // within the staircase
  // Voxel centres within the 2 mm radius span x = -1 ... 1 in most slabs (+-2 only on the axis' exact
  // line): 2 mm plus one spacing.
  EXPECT_NEAR(lv.width_mm[mid], 3.0, 1.01);
  std::int64_t total = 0;
  for (auto n : lv.voxels) total += n;
  EXPECT_EQ(total, static_cast<std::int64_t>(lv.voxel_index.size()));  // one connected piece: every voxel levelled
}

TEST(VertebralColumn, NeckAndSynsacrumAreCutWhereTheWidthChanges) {
  const ColumnPartition p =
      partition_column(column_levels(make_column(bird_column), 1, dvec3(0, 0, 1), dvec3(1, 0, 0)));
  ASSERT_GE(p.neck_end, 0) << p.evidence;
  ASSERT_GE(p.synsacrum_begin, 0) << p.evidence;
  const double step = p.levels.step_mm;
  // Arcs count from the tip voxel, on the neck's rounded end one radius (2 mm) beyond the axis' end.
  const double neck_len = glm::length(kHead - kNeckBase) + 2.0, thorax_len = glm::length(kNeckBase - kThoraxEnd);
  EXPECT_NEAR(p.neck_end * step, neck_len, 2.0 * step) << p.evidence;                      // measured +0.3 mm
  EXPECT_NEAR(p.synsacrum_begin * step, neck_len + thorax_len, 2.5 * step) << p.evidence;  // +2.3 mm
  EXPECT_NEAR(p.neck_width_mm, 3.0, 1.01);
  EXPECT_NEAR(p.thorax_width_mm, 7.0, 1.01);
  EXPECT_NEAR(p.synsacrum_width_mm, 21.0, 1.01);
  EXPECT_NE(p.evidence.find("neck"), std::string::npos);
}

TEST(VertebralColumn, AUniformRodHasNoNeckAndNoSynsacrum) {
  const ColumnPartition p = partition_column(column_levels(
      make_column([](const dvec3& q) { return segment_distance(q, dvec3(0, 0, 55), dvec3(0, 0, -35)) <= 3.0; }), 1,
      dvec3(0, 0, 1), dvec3(1, 0, 0)));
  EXPECT_EQ(p.neck_end, -1) << p.evidence;
  EXPECT_EQ(p.synsacrum_begin, -1) << p.evidence;
  EXPECT_NE(p.evidence.find("no narrower neck"), std::string::npos) << p.evidence;
}

// The neck separated already (its vertebrae apart): the thorax and the synsacrum are left in the piece.
TEST(VertebralColumn, AColumnWithoutItsNeckGivesTheSynsacrumAlone) {
  const LabelMap column = make_column([](const dvec3& q) { return bird_column(q) && q.z <= kNeckBase.z; });
  for (bool look_for_neck : {false, true}) {
    ColumnPartitionOptions o;
    o.find_neck = look_for_neck;
    const ColumnPartition p = partition_column(column_levels(column, 1, dvec3(0, 0, 1), dvec3(1, 0, 0)), o);
    EXPECT_EQ(p.neck_end, -1) << p.evidence;
    ASSERT_GE(p.synsacrum_begin, 0) << p.evidence;
    EXPECT_NEAR(p.synsacrum_begin * p.levels.step_mm, 40.0, 3.0 * p.levels.step_mm) << p.evidence;
    EXPECT_EQ(p.evidence.find("no narrower neck") != std::string::npos, look_for_neck) << p.evidence;
  }
}

TEST(VertebralColumn, AnAbsentLabelIsNamed) {
  try {
    column_levels(make_column(bird_column), 7, dvec3(0, 0, 1), dvec3(1, 0, 0));
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("label 7"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ivorybill::rig
