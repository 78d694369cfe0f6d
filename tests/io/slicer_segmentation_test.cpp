// bones.seg.nrrd: a label map 3D Slicer opens as a segmentation (named, coloured segments) and any NRRD
// reader as plain uchar labels.
#include "io/slicer_segmentation.h"

#include <filesystem>
#include <map>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/nrrd.h"

namespace ivorybill::io {
namespace {

LabelMap two_boxes() {
  LabelMap m;
  m.geometry.dims = {6, 5, 4};
  m.geometry.spacing = {0.5, 0.5, 1.0};
  m.geometry.origin = {-1.0, 2.0, 3.0};
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < 4; ++k)
    for (std::int64_t j = 0; j < 5; ++j)
      for (std::int64_t i = 0; i < 6; ++i)
        if (i >= 1 && i <= 2 && j <= 3 && k >= 1) m.at(i, j, k) = 3;
        else if (i == 5 && j == 4 && k == 0) m.at(i, j, k) = 7;
  return m;
}

TEST(SlicerSegmentation, WritesSegmentsSlicerReadsAndTheVoxelsUnchanged) {
  const auto dir = std::filesystem::temp_directory_path() / "ivorybill_seg_test";
  std::filesystem::create_directories(dir);
  const LabelMap m = two_boxes();
  write_segmentation_nrrd(dir / "bones.seg.nrrd", m, {{"l_humerus", 3, {0.9, 0.6, 0.0}}, {"skull", 7, {0.0, 0.45, 0.7}}});
  const LabelMap back = read_label_map(dir / "bones.seg.nrrd");
  EXPECT_EQ(back.voxels, m.voxels);
  EXPECT_EQ(back.geometry.dims, m.geometry.dims);
  EXPECT_NEAR(back.geometry.origin.z, 3.0, 1e-12);
  std::map<std::string, std::string> kv;
  for (const auto& [k, v] : parse_nrrd_header(dir / "bones.seg.nrrd").key_values) kv[k] = v;
  EXPECT_EQ(kv["Segment0_Name"], "l_humerus");
  EXPECT_EQ(kv["Segment0_LabelValue"], "3");
  EXPECT_EQ(kv["Segment0_Layer"], "0");
  EXPECT_EQ(kv["Segment0_Extent"], "1 2 0 3 1 3");  // i0 i1 j0 j1 k0 k1 of label 3
  EXPECT_EQ(kv["Segment0_Color"], "0.9 0.6 0");
  EXPECT_EQ(kv["Segment1_Name"], "skull");
  EXPECT_EQ(kv["Segment1_Extent"], "5 5 4 4 0 0");
  EXPECT_EQ(kv["Segmentation_MasterRepresentation"], "Binary labelmap");
  std::filesystem::remove_all(dir);
}

TEST(SlicerSegmentation, BadSegmentsAreRefusedByName) {
  const auto file = std::filesystem::temp_directory_path() / "ivorybill_seg_bad.seg.nrrd";
  const LabelMap m = two_boxes();
  EXPECT_THROW(write_segmentation_nrrd(file, m, {{"background", 0, {0.5, 0.5, 0.5}}}), ConfigError);
  EXPECT_THROW(write_segmentation_nrrd(file, m, {{"a", 3, {0.5, 0.5, 0.5}}, {"b", 3, {0.5, 0.5, 0.5}}}), ConfigError);
  try {
    write_segmentation_nrrd(file, m, {{"ulna", 3, {1.5, 0.5, 0.5}}});
    FAIL() << "a colour outside [0, 1] was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ulna"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(file));
}

}  // namespace
}  // namespace ivorybill::io
