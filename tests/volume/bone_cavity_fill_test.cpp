#include "volume/bone_cavity_fill.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "volume/bone_pieces.h"
#include "volume/fill_holes.h"
#include "volume/mask_fixtures.h"

namespace ivorybill::volume {
namespace {

using volume::testing::centred_grid;

// A bone along i, voxel centres inside `inside(radial mm, axial mm)`, on a 0.5 mm grid centred on the origin.
template <class Inside>
LabelMap bone_mask(Inside inside, std::array<std::int64_t, 3> dims = {64, 28, 28}) {
  LabelMap m;
  m.geometry = centred_grid(dims, {0.5, 0.5, 0.5});
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        const glm::dvec3 p = m.geometry.index_to_physical(glm::dvec3(i, j, k));
        m.at(i, j, k) = inside(std::hypot(p.y, p.z), p.x, p) ? 1 : 0;
      }
  return m;
}

// A capped tube: outer radius 5 mm, wall 1 mm (inner radius 4 mm), 24 mm long between the caps' outer faces.
constexpr double kOuter = 5.0, kInner = 4.0, kHalfLength = 12.0, kCap = 1.0;
bool capped_tube(double radial, double axial) {
  if (radial > kOuter || std::abs(axial) > kHalfLength) return false;
  return radial >= kInner || std::abs(axial) >= kHalfLength - kCap;
}

std::int64_t count_value(const LabelMap& m, std::uint8_t value) {
  std::int64_t n = 0;
  for (const auto v : m.voxels) n += v == value;
  return n;
}

// Voxel centres strictly inside the lumen (where the fill belongs).
std::int64_t lumen_voxels(const LabelMap& m) {
  std::int64_t n = 0;
  for (std::int64_t k = 0; k < m.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < m.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < m.geometry.dims[0]; ++i) {
        const glm::dvec3 p = m.geometry.index_to_physical(glm::dvec3(i, j, k));
        n += std::hypot(p.y, p.z) < kInner && std::abs(p.x) < kHalfLength - kCap;
      }
  return n;
}

// Filled voxels whose centre lies outside the bone's outer surface: the outer surface must not move.
std::int64_t filled_outside(const LabelMap& solid) {
  std::int64_t n = 0;
  for (std::int64_t k = 0; k < solid.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < solid.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < solid.geometry.dims[0]; ++i) {
        const glm::dvec3 p = solid.geometry.index_to_physical(glm::dvec3(i, j, k));
        const bool outside = std::hypot(p.y, p.z) > kOuter || std::abs(p.x) > kHalfLength;
        n += outside && solid.at(i, j, k) == kBoneInterior;
      }
  return n;
}

TEST(BoneCavityFill, ClosedTubeIsFilledAsPlainHoleFill) {
  const LabelMap m = bone_mask([](double r, double a, const glm::dvec3&) { return capped_tube(r, a); });
  const BoneCavityFill f = fill_bone_cavities(m);
  EXPECT_EQ(f.pieces, 1);
  EXPECT_EQ(f.enclosed_voxels, lumen_voxels(m));
  EXPECT_EQ(f.perforated_voxels, 0);
  EXPECT_EQ(count_value(f.solid, kBoneMaterial), f.material_voxels);
  EXPECT_EQ(filled_outside(f.solid), 0);
}

// Perforations 2 mm wide (4 voxels) through the 1 mm wall, on four sides and at one cap: a 3D hole fill leaks
// through them and fills nothing; the ball fill bridges them and fills the lumen, plus the plugs.
TEST(BoneCavityFill, PerforatedWallIsBridged) {
  auto perforated = [](double r, double a, const glm::dvec3& p) {
    if (!capped_tube(r, a)) return false;
    const bool hole_y = std::abs(p.z) < 1.0 && std::abs(a - 5.0) < 1.0;
    const bool hole_z = std::abs(p.y) < 1.0 && std::abs(a + 4.0) < 1.0;
    const bool hole_cap = a > 0 && std::hypot(p.y, p.z) < 1.0;
    return !(hole_y || hole_z || hole_cap);
  };
  const LabelMap m = bone_mask(perforated);
  LabelMap plain = m;
  EXPECT_EQ(fill_holes(plain), 0);  // the leak a plain fill suffers
  const BoneCavityFill f = fill_bone_cavities(m);
  const std::int64_t lumen = lumen_voxels(m);
  const std::int64_t filled = f.enclosed_voxels + f.perforated_voxels;
  EXPECT_EQ(f.enclosed_voxels, 0);
  // The lumen and the plugs (each hole is about 2 x 2 x 1 mm: 32 voxels, the cap's ~25), minus the dimple an
  // outside ball presses into each plug.
  EXPECT_GE(filled, lumen) << "lumen " << lumen;
  EXPECT_LE(filled, lumen + 5 * 32);
  EXPECT_EQ(filled_outside(f.solid), 0);
  EXPECT_GE(f.cavities_accepted, 1);
}

// A cortex that is mostly gone (the threshold keeping only patches): holes wider than max_gap_mm stay open.
TEST(BoneCavityFill, GapWiderThanTheLimitStaysOpen) {
  auto slit = [](double r, double a, const glm::dvec3& p) {
    return capped_tube(r, a) && !(p.z > 0 && std::abs(p.y) < 2.5);
  };
  const LabelMap m = bone_mask(slit);
  BoneCavityFillOptions o;
  o.max_gap_mm = 4.0;  // the slit is 5 mm wide
  const BoneCavityFill f = fill_bone_cavities(m, o);
  EXPECT_EQ(f.enclosed_voxels + f.perforated_voxels, 0);
  o.max_gap_mm = 7.0;  // balls up to 3.5 mm fit the 4 mm lumen and no longer pass the slit
  const BoneCavityFill wide = fill_bone_cavities(m, o);
  EXPECT_GT(wide.perforated_voxels, lumen_voxels(m) / 2);
}

TEST(BoneCavityFill, SolidRodAndOpenPipeGetNothing) {
  const LabelMap rod =
      bone_mask([](double r, double a, const glm::dvec3&) { return r <= kOuter && std::abs(a) < kHalfLength; });
  const BoneCavityFill f = fill_bone_cavities(rod);
  EXPECT_EQ(f.enclosed_voxels + f.perforated_voxels, 0);
  EXPECT_EQ(f.solid.voxels, rod.voxels);
  // A pipe open at both ends: its 8 mm openings let every ball out, so its bore is outside.
  const LabelMap pipe = bone_mask(
      [](double r, double a, const glm::dvec3&) { return r <= kOuter && r >= kInner && std::abs(a) < kHalfLength; });
  EXPECT_EQ(fill_bone_cavities(pipe).perforated_voxels, 0);
}

// A half-pipe (a trough, 3/4 of the tube's wall) cups a region a ball fits into, but the open side is the
// trough's width: the region is not a cavity, and the crevices of a curved surface are not either.
TEST(BoneCavityFill, TroughIsNotACavity) {
  auto trough = [](double r, double a, const glm::dvec3& p) {
    return capped_tube(r, a) && !(p.z > 0 && std::abs(p.y) < 3.5) && r >= kInner - 1e-9;
  };
  const LabelMap m = bone_mask(trough);
  BoneCavityFillOptions o;
  o.max_gap_mm = 6.0;
  const BoneCavityFill f = fill_bone_cavities(m, o);
  EXPECT_EQ(f.enclosed_voxels + f.perforated_voxels, 0);
}

// Two half shells that do not touch enclose a space together; a cavity belongs to one bone, so it stays empty.
TEST(BoneCavityFill, SpaceBetweenTwoPiecesIsNotFilled) {
  auto halves = [](double r, double a, const glm::dvec3&) { return capped_tube(r, a) && std::abs(a) > 0.6; };
  const LabelMap m = bone_mask(halves);
  const BoneCavityFill f = fill_bone_cavities(m);
  EXPECT_EQ(f.pieces, 2);
  EXPECT_EQ(f.enclosed_voxels + f.perforated_voxels, 0);
}

TEST(BoneCavityFill, RejectsBadInput) {
  BoneCavityFillOptions o;
  o.max_gap_mm = -1;
  const LabelMap m = bone_mask([](double r, double a, const glm::dvec3&) { return capped_tube(r, a); });
  EXPECT_THROW(fill_bone_cavities(m, o), ConfigError);
  o = {};
  o.min_enclosure = 1.5;
  EXPECT_THROW(fill_bone_cavities(m, o), ConfigError);
  LabelMap empty = m;
  std::fill(empty.voxels.begin(), empty.voxels.end(), 0);
  EXPECT_THROW(fill_bone_cavities(empty), InvalidInputError);
}

// A pneumatized tube (air inside) and a marrow-filled one (soft tissue inside): the pieces' cavities are split by
// their HU, and envelope = material + cavity.
TEST(BonePieces, CavitySplitIntoAirAndMarrow) {
  auto two_tubes = [](double, double, const glm::dvec3& p) {
    const double y = std::abs(p.y) - 6.5;  // tubes centred at y = +-6.5 mm
    return capped_tube(std::hypot(y, p.z), p.x);
  };
  const LabelMap m = bone_mask(two_tubes, {64, 60, 28});
  const BoneCavityFill f = fill_bone_cavities(m);
  Volume hu;
  hu.geometry = m.geometry;
  hu.voxels.resize(m.voxels.size());
  for (std::int64_t k = 0; k < m.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < m.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < m.geometry.dims[0]; ++i) {
        const glm::dvec3 p = m.geometry.index_to_physical(glm::dvec3(i, j, k));
        const bool bone = m.at(i, j, k) != 0;
        hu.at(i, j, k) = static_cast<std::int16_t>(bone ? 1000 : p.y < 0 ? -1000 : 60);  // air in the tube at y < 0
      }
  const std::vector<BonePiece> pieces = measure_bone_pieces(f.solid, hu, -450.0);
  ASSERT_EQ(pieces.size(), 2u);
  const double voxel_mm3 = 0.125;
  std::int64_t lumen_of_one = 0;  // voxel centres inside one tube's lumen (both tubes sample alike)
  for (std::int64_t k = 0; k < m.geometry.dims[2]; ++k)
    for (std::int64_t j = 0; j < m.geometry.dims[1]; ++j)
      for (std::int64_t i = 0; i < m.geometry.dims[0]; ++i) {
        const glm::dvec3 p = m.geometry.index_to_physical(glm::dvec3(i, j, k));
        lumen_of_one += p.y > 0 && std::hypot(p.y - 6.5, p.z) < kInner && std::abs(p.x) < kHalfLength - kCap;
      }
  const double lumen_mm3 = static_cast<double>(lumen_of_one) * voxel_mm3;
  EXPECT_NEAR(lumen_mm3, std::numbers::pi * kInner * kInner * 2 * (kHalfLength - kCap), 0.05 * lumen_mm3);
  for (const BonePiece& p : pieces) {
    EXPECT_NEAR(p.envelope_mm3, p.material_mm3 + p.cavity_mm3, 1e-9);
    EXPECT_NEAR(p.envelope_mm3, static_cast<double>(p.voxels) * voxel_mm3, 1e-9);
    EXPECT_NEAR(p.cavity_mm3, lumen_mm3, 1e-9);
    const bool air_tube = p.centroid_mm.y < 0;
    EXPECT_NEAR(p.centroid_mm.y, air_tube ? -6.5 : 6.5, 0.05);
    EXPECT_EQ(p.cavity_air_mm3 > 0, air_tube);
    EXPECT_EQ(p.cavity_soft_tissue_mm3 > 0, !air_tube);
    EXPECT_EQ(p.sample_mm.size(), 64u);
  }
  Volume wrong = hu;
  wrong.geometry.dims[0] -= 1;
  EXPECT_THROW(measure_bone_pieces(f.solid, wrong, -450.0), InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::volume
