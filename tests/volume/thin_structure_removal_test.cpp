// Feather removal on a shape built in code: an "arm" (cylinder along y, radius 8 mm) with a "feather" on
// one side (a rachis rod of radius 0.5 mm from the skin, carrying a 0.3 mm vane from 4 mm out) and a
// 1.2 mm "patagium" sheet attached along the arm on the other; partial-volume HU (4³ sub-samples),
// sample-phantom spacing 1.04 × 1.04 × 1.667 mm and its PSF (sigma 0.5 voxel).
#include "volume/thin_structure_removal.h"

#include <algorithm>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "mask_fixtures.h"

namespace ivorybill::volume {
namespace {

constexpr double kAir = -1000, kTissue = 60;

enum Part { none = 0, body = 1, vane = 2, patagium = 3 };

// Which part a point lies in (mm): sheets tilted a little against the grid.
Part part_at(const glm::dvec3& p) {
  if (std::hypot(p.x, p.z) <= 8) return body;
  const glm::dvec3 n = glm::normalize(glm::dvec3(0.0, 0.25, 1.0));
  const double h = glm::dot(p, n);
  if (p.x >= 7 && p.x <= 34 && std::hypot(p.y, p.z) <= 0.5) return vane;  // rachis
  if (p.x >= 12 && p.x <= 34 && std::abs(p.y) <= 8 && std::abs(h) <= 0.15) return vane;
  if (p.x <= -7 && p.x >= -32 && std::abs(p.y) <= 14 && std::abs(h) <= 0.6) return patagium;
  return none;
}

struct Scene {
  Volume hu;
  LabelMap truth;  // Part of the voxel centre
};

// Partial-volume HU of the parts `part_at` places (n³ sub-samples per voxel), blurred by the phantom's PSF.
Scene render(Part (*part_at)(const glm::dvec3&), const std::array<std::int64_t, 3>& dims, const glm::dvec3& spacing,
             int n = 4) {
  Scene s;
  s.hu.geometry = testing::centred_grid(dims, spacing);
  const auto& g = s.hu.geometry;
  s.hu.voxels.resize(static_cast<std::size_t>(g.voxel_count()));
  s.truth.geometry = g;
  s.truth.voxels.resize(s.hu.voxels.size());
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        int hits = 0;
        for (int c = 0; c < n; ++c)
          for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a)
              hits += part_at(g.index_to_physical(glm::dvec3(i + (a + 0.5) / n - 0.5, j + (b + 0.5) / n - 0.5,
                                                             k + (c + 0.5) / n - 0.5))) != none;
        s.hu.at(i, j, k) = static_cast<std::int16_t>(std::lround(kAir + (kTissue - kAir) * hits / double(n * n * n)));
        s.truth.at(i, j, k) = static_cast<std::uint8_t>(part_at(g.index_to_physical(glm::dvec3(i, j, k))));
      }
  // The phantom's PSF: a Gaussian of sigma 0.5 voxel along each axis (docs/phantom.md).
  const double w[3] = {std::exp(-2.0), 1.0, std::exp(-2.0)};
  const double sum = w[0] + w[1] + w[2];
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> src(s.hu.voxels.begin(), s.hu.voxels.end());
    const std::int64_t stride = axis == 0 ? 1 : axis == 1 ? g.dims[0] : g.dims[0] * g.dims[1];
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const std::int64_t c[3] = {i, j, k};
          const std::int64_t n = static_cast<std::int64_t>(g.linear_index(i, j, k));
          double v = 0;
          for (int t = -1; t <= 1; ++t) {
            const std::int64_t at = std::clamp<std::int64_t>(c[axis] + t, 0, g.dims[axis] - 1) - c[axis];
            v += w[t + 1] * src[static_cast<std::size_t>(n + at * stride)];
          }
          s.hu.voxels[static_cast<std::size_t>(n)] = static_cast<std::int16_t>(std::lround(v / sum));
        }
  }
  return s;
}

Scene scene() { return render(part_at, {72, 40, 24}, {1.04, 1.04, 1.667}); }

// The mask a low threshold gives (10% of the contrast), so the 0.3 mm vane is in it.
LabelMap low_mask(const Volume& hu) {
  LabelMap m;
  m.geometry = hu.geometry;
  m.voxels.resize(hu.voxels.size());
  for (std::size_t n = 0; n < hu.voxels.size(); ++n) m.voxels[n] = hu.voxels[n] >= kAir + 0.1 * (kTissue - kAir);
  return m;
}

ThinStructureOptions options() {
  ThinStructureOptions o;
  o.air_hu = kAir;
  o.tissue_hu = kTissue;
  o.min_island_mm3 = 5;
  return o;
}

TEST(ThinStructureRemoval, RemovesTheVaneKeepsBodyAndPatagium) {
  const Scene s = scene();
  LabelMap mask = low_mask(s.hu);
  const LabelMap before = mask;
  const ThinStructureResult r = remove_thin_structures(s.hu, mask, options());
  std::int64_t vane_in = 0, vane_left = 0, pat_in = 0, pat_left = 0, body_in = 0, body_left = 0;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) {
    if (!before.voxels[n]) continue;
    // By region: beyond the arm's surface (x > 9.5 mm: feather; x < -9.5 mm: patagium), inside it: body.
    const auto& g = s.hu.geometry;
    const std::int64_t i = static_cast<std::int64_t>(n) % g.dims[0],
                       j = (static_cast<std::int64_t>(n) / g.dims[0]) % g.dims[1],
                       k = static_cast<std::int64_t>(n) / (g.dims[0] * g.dims[1]);
    const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
    const int t = p.x > 9.5 ? vane : p.x < -9.5 ? patagium : std::hypot(p.x, p.z) < 7 ? body : none;
    if (t == none) continue;
    (t == vane ? vane_in : t == patagium ? pat_in : body_in) += 1;
    if (mask.voxels[n]) (t == vane ? vane_left : t == patagium ? pat_left : body_left) += 1;
  }
  ASSERT_GT(vane_in, 50);
  EXPECT_EQ(vane_left, 0);
  EXPECT_GE(static_cast<double>(pat_left), 0.95 * static_cast<double>(pat_in));
  EXPECT_GE(static_cast<double>(body_left), 0.995 * static_cast<double>(body_in));  // no peel of the body
  std::int64_t removed = 0;
  for (auto v : r.removed.voxels) removed += v;
  EXPECT_EQ(removed, r.removed_voxels);
  EXPECT_NEAR(r.removed_mm3, static_cast<double>(removed) * s.hu.geometry.voxel_volume_mm3(), 1e-6);
}

TEST(ThinStructureRemoval, ThicknessBelowTheResolvableLimitIsAConfigError) {
  const Scene s = scene();
  LabelMap mask = low_mask(s.hu);
  ThinStructureOptions o = options();
  o.min_thickness_mm = 0.01;  // below 5% of 1.04 mm
  try {
    remove_thin_structures(s.hu, mask, o);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("min_thickness_mm is 0.01 mm, below the 0.052 mm"), std::string::npos)
        << e.what();
  }
  o.min_thickness_mm = 7;  // beyond what a 3 mm window measures
  EXPECT_THROW(remove_thin_structures(s.hu, mask, o), ConfigError);
}

TEST(ThinStructureRemoval, ThicknessLargerThanTheBodyIsAnInputError) {
  // Only the 1.2 mm sheet: a 2 mm limit would remove all of it.
  Scene s = scene();
  LabelMap mask = low_mask(s.hu);
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (s.truth.voxels[n] != patagium) mask.voxels[n] = 0;
  ThinStructureOptions o = options();
  o.min_thickness_mm = 2.0;
  try {
    remove_thin_structures(s.hu, mask, o);
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("as thick as the body"), std::string::npos) << e.what();
  }
}

// The second pass tells stacked vanes from the patagium by the median thickness of a loose sheet piece:
// the 1.2 mm sheet here reads ~1.3 mm, so a stack limit of 1.45 mm keeps it and a limit of 1.0 mm takes it
// as a stack (and nothing of the arm, whose surface layer touches the body everywhere).
TEST(ThinStructureRemoval, SecondPassTakesLooseSheetsThickerThanTheStackLimit) {
  const Scene s = scene();
  const auto& g = s.hu.geometry;
  auto count = [&](const LabelMap& m, bool patagium_side) {
    std::int64_t c = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
          const bool in = patagium_side ? p.x < -9.5 : std::hypot(p.x, p.z) < 7;
          c += in && m.at(i, j, k) != 0;
        }
    return c;
  };
  const LabelMap before = low_mask(s.hu);
  ThinStructureOptions o = options();
  o.min_attachment_mm2 = 0;
  LabelMap kept = before;
  const ThinStructureResult rk = remove_thin_structures(s.hu, kept, o);
  EXPECT_GE(static_cast<double>(count(kept, true)), 0.95 * static_cast<double>(count(before, true)));
  EXPECT_EQ(rk.sheet_pieces, 0);
  // Step 6 adds voxels only to the sheet (outside the arm, on the patagium side), none elsewhere.
  std::int64_t added_elsewhere = 0, added = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        if (!kept.at(i, j, k) || before.at(i, j, k)) continue;
        ++added;
        const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
        added_elsewhere += !(p.x < -7 && std::abs(p.y) <= 16);
      }
  EXPECT_EQ(added, rk.added_voxels);
  EXPECT_EQ(added_elsewhere, 0);
  o.stack_min_thickness_mm = 1.0;
  LabelMap taken = before;
  const ThinStructureResult rt = remove_thin_structures(s.hu, taken, o);
  EXPECT_GE(rt.sheet_pieces, 1);
  EXPECT_LE(static_cast<double>(count(taken, true)), 0.1 * static_cast<double>(count(before, true)));
  EXPECT_GE(static_cast<double>(count(taken, false)), 0.995 * static_cast<double>(count(before, false)));
  o.stack_min_thickness_mm = -1;
  EXPECT_THROW(remove_thin_structures(s.hu, taken, o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::volume

namespace ivorybill::volume {
namespace {

// At the thesis scan's 0.26 × 0.26 × 0.518 mm voxels: an arm (radius 4.5 mm along y) with the 1.2 mm patagium
// attached along it on one side and, on the other, a stack of vanes (1.8 mm, as the tucked remiges read)
// rooted in the arm over 8 mm. The arm's partly filled surface voxels read thinner than sheet_max along the
// surface there, a connected sheet that joins the two into one loose piece, kept for the patagium's long
// attachment; peeling that layer (one at this spacing) parts them, and the stack, hanging by its root, goes.
Part arm_patagium_stack(const glm::dvec3& p) {
  if (std::hypot(p.x, p.z) <= 4.5) return body;
  const glm::dvec3 n = glm::normalize(glm::dvec3(0.0, 0.2, 1.0));
  const double h = glm::dot(p, n);
  if (p.x >= 3 && p.x <= 20 && std::abs(p.y) <= 4 && std::abs(h) <= 0.9) return vane;
  if (p.x <= -3 && p.x >= -20 && std::abs(p.y) <= 10 && std::abs(h) <= 0.6) return patagium;
  return none;
}

TEST(ThinStructureRemoval, FineVoxelsPeelTheArmsSurfaceLayerSoAStackBesideThePatagiumGoes) {
  const Scene s = render(arm_patagium_stack, {170, 92, 32}, {0.26, 0.26, 0.518}, 3);
  const LabelMap before = low_mask(s.hu);
  auto left = [&](const LabelMap& m, Part part) {
    std::int64_t in = 0, kept = 0;
    for (std::size_t n = 0; n < m.voxels.size(); ++n)
      if (s.truth.voxels[n] == part && before.voxels[n]) {
        ++in;
        kept += m.voxels[n] != 0;
      }
    return static_cast<double>(kept) / static_cast<double>(std::max<std::int64_t>(in, 1));
  };
  ThinStructureOptions o = options();
  o.peel_body_shell = false;
  LabelMap unpeeled = before;
  const ThinStructureResult ru = remove_thin_structures(s.hu, unpeeled, o);
  EXPECT_EQ(ru.shell_layers_peeled, 0);
  EXPECT_GE(left(unpeeled, vane), 0.5);  // joined to the patagium: kept with it

  LabelMap peeled = before;
  const ThinStructureResult r = remove_thin_structures(s.hu, peeled, options());
  EXPECT_EQ(r.shell_layers_peeled, 1);  // 2.6² / (8 × 3) = 0.28 mm: one whole 0.26 mm layer
  EXPECT_GE(r.sheet_pieces, 1);
  EXPECT_LE(left(peeled, vane), 0.05);
  EXPECT_GE(left(peeled, patagium), 0.95);
  EXPECT_GE(left(peeled, body), 0.995);
  std::printf("stack left %.3f without the peel, %.3f with it; patagium %.3f, arm %.4f\n", left(unpeeled, vane),
              left(peeled, vane), left(peeled, patagium), left(peeled, body));
}

}  // namespace
}  // namespace ivorybill::volume
