// The mask stages' computation (stages/masks.h) on a specimen that fills a small part of its field: the result
// is cropped to the specimen, its holes and islands are those of the whole field, and its box is given in the
// field's voxels.
#include "pipeline/stages/masks.h"

#include <gtest/gtest.h>

#include "volume/crop.h"

namespace ivorybill::pipeline::stages {
namespace {

// A field of 80 x 70 x 60 voxels of air. The specimen, a tissue box over voxels [40, 60) x [30, 50) x
// [20, 40), holds two air cavities: one closed (4 x 4 x 4 voxels), one open to the outside by a channel through
// the wall. A speck of tissue (2 x 2 x 2 voxels, 0.3 mm3) lies far from it.
struct Field {
  Volume hu;
  std::int64_t closed_cavity_voxels = 4 * 4 * 4;
};

Field make_field() {
  Field f;
  ImageGeometry& g = f.hu.geometry;
  g.dims = {80, 70, 60};
  g.spacing = glm::dvec3(0.264, 0.264, 0.518);  // the thesis scan's spacing: sums of it round in the last bits
  g.origin = glm::dvec3(-10.1, 5.3, 3.7);
  f.hu.voxels.assign(static_cast<std::size_t>(g.voxel_count()), -1000);
  auto in = [](std::int64_t v, std::int64_t lo, std::int64_t hi) { return v >= lo && v < hi; };
  for (std::int64_t k = 0; k < 60; ++k)
    for (std::int64_t j = 0; j < 70; ++j)
      for (std::int64_t i = 0; i < 80; ++i) {
        const bool box = in(i, 40, 60) && in(j, 30, 50) && in(k, 20, 40);
        const bool closed = in(i, 44, 48) && in(j, 34, 38) && in(k, 24, 28);
        const bool open = in(i, 52, 56) && in(j, 40, 44) && in(k, 30, 34);
        const bool channel = in(i, 53, 55) && in(j, 41, 43) && k >= 34;  // from the open cavity out through the top
        const bool speck = in(i, 5, 7) && in(j, 5, 7) && in(k, 5, 7);
        if ((box && !closed && !open && !channel) || speck) f.hu.at(i, j, k) = 0;
      }
  return f;
}

TEST(Masks, CroppedToTheSpecimenWithTheHolesAndIslandsOfTheWholeField) {
  const Field f = make_field();
  MaskSettings s;
  s.threshold_hu = -500.0;
  s.fill_holes = true;
  s.min_island_mm3 = 5.0;
  s.artifact = "skin_mask";
  nlohmann::json metrics;
  const LabelMap mask = compute_mask(f.hu, s, nullptr, metrics);
  const double voxel_mm3 = f.hu.geometry.voxel_volume_mm3();
  EXPECT_DOUBLE_EQ(metrics["holes_filled_mm3"].get<double>(), f.closed_cavity_voxels * voxel_mm3);
  EXPECT_EQ(metrics["islands"]["removed"].get<std::int64_t>(), 1) << metrics["islands"].dump();
  // The pieces' boxes in the field's voxels.
  const auto& islands = metrics["islands"];
  ASSERT_EQ(islands["kept_components"].size(), 1u);
  EXPECT_EQ(islands["kept_components"][0]["bbox_min_ijk"], nlohmann::json({40, 30, 20}));
  EXPECT_EQ(islands["kept_components"][0]["bbox_max_ijk"], nlohmann::json({59, 49, 39}));
  ASSERT_EQ(islands["largest_removed_components"].size(), 1u);
  EXPECT_EQ(islands["largest_removed_components"][0]["bbox_min_ijk"], nlohmann::json({5, 5, 5}));
  // The box in the field's voxels, two voxels of margin around the specimen.
  EXPECT_EQ(metrics["bounding_box_voxels"]["first"], nlohmann::json({38, 28, 18}));
  EXPECT_EQ(metrics["bounding_box_voxels"]["end"], nlohmann::json({62, 52, 42}));
  ASSERT_EQ(mask.geometry.dims, (std::array<std::int64_t, 3>{24, 24, 24}));
  // On the volume's grid exactly: the volume cropped to the box must match the mask voxel for voxel.
  EXPECT_EQ(mask.geometry.origin, f.hu.geometry.index_to_physical(glm::dvec3(38, 28, 18)));
  // Voxel by voxel: the closed cavity filled, the open one and its channel left, the margin empty.
  const volume::IndexBox box = volume::box_in(f.hu.geometry, mask.geometry);
  std::int64_t wrong = 0, kept = 0;
  for (std::int64_t k = 0; k < 24; ++k)
    for (std::int64_t j = 0; j < 24; ++j)
      for (std::int64_t i = 0; i < 24; ++i) {
        const std::int64_t a = i + box.lo[0], b = j + box.lo[1], c = k + box.lo[2];
        const bool closed = a >= 44 && a < 48 && b >= 34 && b < 38 && c >= 24 && c < 28;
        const bool expected = f.hu.at(a, b, c) == 0 || closed;
        wrong += (mask.at(i, j, k) != 0) != expected;
        kept += mask.at(i, j, k) != 0;
      }
  EXPECT_EQ(wrong, 0);
  EXPECT_DOUBLE_EQ(metrics["mask_mm3"].get<double>(), static_cast<double>(kept) * voxel_mm3);
}

}  // namespace
}  // namespace ivorybill::pipeline::stages
