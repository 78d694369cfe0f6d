// Mask edits: boxes and polygons in both frames on a small grid with a known answer, and the messages of
// bad files.
#include "volume/mask_edits.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "mask_fixtures.h"
#include "volume/crop.h"

namespace ivorybill::volume {
namespace {

ImageGeometry grid() {  // 20 × 20 × 10, 0.5 × 0.5 × 2 mm, voxel 0 at (10, 20, 30) mm
  ImageGeometry g;
  g.dims = {20, 20, 10};
  g.spacing = {0.5, 0.5, 2.0};
  g.origin = {10, 20, 30};
  return g;
}

LabelMap full(const ImageGeometry& g, std::uint8_t v) {
  LabelMap m;
  m.geometry = g;
  m.voxels.assign(static_cast<std::size_t>(g.voxel_count()), v);
  return m;
}

std::string message_of(const std::string& yaml, const ImageGeometry& g) {
  try {
    LabelMap m = full(g, 1);
    const LabelMap ref = m;
    apply_mask_edits(m, parse_mask_edits(yaml, "edits.yaml"), g, &ref);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MaskEdits, BoxesAndPolygonsInBothFrames) {
  const ImageGeometry g = grid();
  LabelMap m = full(g, 1);
  const LabelMap reference = m;
  const MaskEdits e = parse_mask_edits(R"(
format: ivorybill.mask_edits
version: 1
edits:
  - action: erase
    frame: voxel
    box: {min: [2, 3, 1], max: [5, 4, 2]}      # 4 × 2 × 2 = 16 voxels
  - action: erase
    box: {min: [10, 20, 30], max: [10.9, 20.4, 30]}   # i 0..1, j 0, k 0: 2 voxels
  - action: erase
    label: square
    frame: voxel
    polygon: [[9.5, 9.5], [13.5, 9.5], [13.5, 12.5], [9.5, 12.5]]   # i 10..13, j 10..12: 12 per slice
    slices: [5, 7]
  - action: keep
    frame: voxel
    box: {min: [2, 3, 1], max: [2, 3, 1]}      # restores one voxel of the first box
)",
                                       "edits.yaml");
  ASSERT_EQ(e.edits.size(), 4u);
  EXPECT_EQ(e.edits[2].line, 10);
  const MaskEditReport r = apply_mask_edits(m, e, g, &reference);
  ASSERT_EQ(r.items.size(), 4u);
  EXPECT_EQ(r.items[0].changed_voxels, 16);
  EXPECT_EQ(r.items[1].changed_voxels, 2);
  EXPECT_EQ(r.items[2].changed_voxels, 36);
  EXPECT_EQ(r.items[2].label, "square");
  EXPECT_EQ(r.items[3].changed_voxels, 1);
  EXPECT_EQ(testing::count_nonzero(m), g.voxel_count() - 16 - 2 - 36 + 1);
  EXPECT_EQ(m.at(2, 3, 1), 1);
  EXPECT_EQ(m.at(3, 3, 1), 0);
  EXPECT_EQ(m.at(10, 10, 6), 0);
  EXPECT_EQ(m.at(14, 10, 6), 1);
}

TEST(MaskEdits, VoxelFrameIndexesTheVolumeOnACroppedMask) {
  const ImageGeometry g = grid();
  const LabelMap whole = full(g, 1);
  LabelMap cropped = crop(whole, IndexBox{{4, 4, 2}, {16, 16, 8}});
  const MaskEdits e = parse_mask_edits("edits:\n  - {action: erase, frame: voxel, box: {min: [5, 5, 3], max: [5, 5, 3]}}\n",
                                       "edits.yaml");
  apply_mask_edits(cropped, e, g);
  EXPECT_EQ(cropped.at(1, 1, 1), 0);
  EXPECT_EQ(testing::count_nonzero(cropped), cropped.geometry.voxel_count() - 1);
}

TEST(MaskEdits, ErrorsNameFileLineFieldValueAndLimit) {
  const ImageGeometry g = grid();
  EXPECT_EQ(message_of("edits:\n  - action: remove\n    box: {min: [0, 0, 0], max: [1, 1, 1]}\n", g),
            "edits.yaml:2: edits[0].action: 'remove'; allowed: erase, add, keep");
  EXPECT_EQ(message_of("edits:\n  - action: erase\n    frame: voxel\n    polygon: [[0, 0], [3, 0], [3, 3]]\n"
                       "    slices: [5, 30]\n", g),
            "edits.yaml:2: edits[0].slices: [5, 30] is outside the volume's axial slices (0 … 9)");
  EXPECT_NE(message_of("edits:\n  - action: erase\n    boxx: {min: [0, 0, 0], max: [1, 1, 1]}\n", g)
                .find("edits.yaml:3: edits[0]: unknown key 'boxx'"), std::string::npos);
  EXPECT_NE(message_of("edits:\n  - action: erase\n    box: {min: [0, 0, 0], max: [1, 1, 1]}\n", g)
                .find("x range [0, 1] mm lies outside the volume (10.00 … 19.50 mm)"), std::string::npos);
  EXPECT_NE(message_of("edits:\n  - action: erase\n    box: {min: [12, 0, 0], max: [11, 1, 1]}\n", g)
                .find("max[0] = 11 is below min[0] = 12"), std::string::npos);
  EXPECT_NE(message_of("edits:\n  - action: erase\n    box: {min: [a, 0, 0], max: [11, 1, 1]}\n", g)
                .find("edits[0].box.min[0]: expected a number, got 'a'"), std::string::npos);
  LabelMap m = full(g, 1);
  EXPECT_THROW(apply_mask_edits(m, parse_mask_edits("edits:\n  - {action: keep, box: {min: [10, 20, 30], max: [11, 21, 31]}}\n",
                                                    "edits.yaml"), g),
               ConfigError);
  EXPECT_THROW(read_mask_edits("/nonexistent/edits.yaml"), IOError);
}

}  // namespace
}  // namespace ivorybill::volume
