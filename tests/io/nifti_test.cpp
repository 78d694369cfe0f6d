#include "io/nifti.h"

#include <cmath>
#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "volume_fixtures.h"

namespace ivorybill::io {
namespace {

using namespace fixtures;
using ::testing::HasSubstr;

// A NIfTI-1 single-file header (NIfTI-1 standard, nifti1.h field offsets) for the 4×3×2 volume.
struct NiftiBuilder {
  std::string bytes = std::string(352, '\0');  // 348-byte header + 4-byte extension flag
  bool swap = false;

  template <class T>
  void put(std::size_t offset, T value) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    if (swap)
      for (std::size_t n = 0; n < sizeof(T) / 2; ++n) std::swap(b[n], b[sizeof(T) - 1 - n]);
    std::memcpy(bytes.data() + offset, b, sizeof(T));
  }
  NiftiBuilder(bool swapped, std::int16_t datatype, std::int16_t bitpix) : swap(swapped) {
    put<std::int32_t>(0, 348);
    std::int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
    for (int n = 0; n < 8; ++n) put<std::int16_t>(40 + 2 * n, dim[n]);
    put<std::int16_t>(70, datatype);
    put<std::int16_t>(72, bitpix);
    float pixdim[8] = {1, 0.5f, 0.75f, 2, 1, 1, 1, 1};
    for (int n = 0; n < 8; ++n) put<float>(76 + 4 * n, pixdim[n]);
    put<float>(108, 352);  // vox_offset
    bytes[123] = 2;        // xyzt_units: mm
    std::memcpy(bytes.data() + 344, "n+1\0", 4);
  }
  // sform rows (RAS): the known LPS geometry with x and y negated.
  void known_sform() {
    put<std::int16_t>(254, 1);
    const float rows[3][4] = {{0, 0.75f, 0, -10}, {-0.5f, 0, 0, 20}, {0, 0, 2, 30}};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) put<float>(280 + 16 * r + 4 * c, rows[r][c]);
  }
  // The same orientation as a quaternion: RAS rotation R with columns (0,-1,0), (1,0,0), (0,0,1) is a
  // rotation of -90° about z: (a, b, c, d) = (cos 45°, 0, 0, -sin 45°).
  void known_qform() {
    put<std::int16_t>(252, 1);
    put<float>(256, 0.0f);
    put<float>(260, 0.0f);
    put<float>(264, static_cast<float>(-std::sqrt(0.5)));
    put<float>(268, -10);
    put<float>(272, 20);
    put<float>(276, 30);
  }
};

TEST(Nifti, SformGivesLpsGeometryAndScaling) {
  testing::ScratchDir dir;
  NiftiBuilder b(false, 4, 16);
  b.known_sform();
  b.put<float>(112, 2.0f);    // scl_slope
  b.put<float>(116, -50.0f);  // scl_inter
  std::vector<int> stored;
  for (auto v : known_voxels()) stored.push_back((v + 50) / 2);  // only even values survive halving
  write_file(dir / "a.nii", b.bytes + encode<std::int16_t>(stored));
  ReadResult r = read_nifti(dir / "a.nii");
  expect_geometry_near(r.volume.geometry, known_geometry(), 1e-6);
  for (int n = 0; n < 24; ++n) EXPECT_EQ(r.volume.voxels[n], 2 * stored[n] - 50);
  EXPECT_EQ(r.header.rescale_slope, 2.0);
}

TEST(Nifti, QformMatchesSformAndSlopeZeroMeansNone) {
  testing::ScratchDir dir;
  NiftiBuilder b(false, 4, 16);
  b.known_qform();
  write_file(dir / "q.nii", b.bytes + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_nifti(dir / "q.nii");
  expect_geometry_near(r.volume.geometry, known_geometry(), 1e-6);
  expect_known_voxels(r.volume);
  EXPECT_EQ(r.header.rescale_slope, 1.0);
}

TEST(Nifti, ByteSwappedHeaderAndData) {
  testing::ScratchDir dir;
  NiftiBuilder b(true, 512, 16);  // uint16, big-endian file
  b.known_sform();
  b.put<float>(116, -1024.0f);
  b.put<float>(112, 1.0f);
  std::vector<int> stored;
  for (auto v : known_voxels()) stored.push_back(v + 1024);
  write_file(dir / "be.nii", b.bytes + encode<std::uint16_t>(stored, true));
  ReadResult r = read_nifti(dir / "be.nii");
  expect_known_voxels(r.volume);
  expect_geometry_near(r.volume.geometry, known_geometry(), 1e-6);
}

TEST(Nifti, GzipSingleFile) {
  testing::ScratchDir dir;
  NiftiBuilder b(false, 16, 32);  // float32
  b.known_sform();
  write_file(dir / "g.nii.gz", compress(b.bytes + encode<float>(known_voxels())));
  VolumeHeader h = read_nifti_header(dir / "g.nii.gz");
  EXPECT_TRUE(h.compressed);
  EXPECT_EQ(h.scalar_type, "float32");
  ReadResult r = read_nifti(dir / "g.nii.gz");
  expect_known_voxels(r.volume);
}

TEST(Nifti, NoOrientationWarnsAndUsesPixdim) {
  testing::ScratchDir dir;
  NiftiBuilder b(false, 4, 16);
  write_file(dir / "p.nii", b.bytes + encode<std::int16_t>(known_voxels()));
  ReadResult r = read_nifti(dir / "p.nii");
  EXPECT_EQ(r.volume.geometry.spacing, glm::dvec3(0.5, 0.75, 2));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_THAT(r.warnings[0], HasSubstr("no orientation"));
}

TEST(Nifti, FourDimensionalAndBadDatatypeAreNamed) {
  testing::ScratchDir dir;
  NiftiBuilder b(false, 4, 16);
  b.put<std::int16_t>(40, 4);
  b.put<std::int16_t>(48, 5);  // dim[4] = 5 time points
  write_file(dir / "t.nii", b.bytes);
  expect_error<InvalidInputError>([&] { read_nifti(dir / "t.nii"); }, {"t.nii", "dim[4] is 5"});
  NiftiBuilder c(false, 128, 24);  // RGB24
  write_file(dir / "rgb.nii", c.bytes);
  expect_error<InvalidInputError>([&] { read_nifti(dir / "rgb.nii"); }, {"rgb.nii", "datatype is 128"});
  NiftiBuilder d(false, 4, 32);
  write_file(dir / "bp.nii", d.bytes);
  expect_error<InvalidInputError>([&] { read_nifti(dir / "bp.nii"); }, {"bp.nii", "bitpix is 32"});
}

TEST(Nifti, ShearedSformWithoutQformIsAnError) {
  testing::ScratchDir dir;
  NiftiBuilder b(false, 4, 16);
  b.known_sform();
  b.put<float>(280, 0.5f);  // srow_x[0]: the i axis no longer orthogonal to j
  write_file(dir / "s.nii", b.bytes + encode<std::int16_t>(known_voxels()));
  expect_error<InvalidInputError>([&] { read_nifti(dir / "s.nii"); }, {"s.nii", "sform", "sheared"});
}

}  // namespace
}  // namespace ivorybill::io
