// The label rule, pruning and the octree volume integration on small parts with known answers.
#include "phantom/model.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "phantom/volumes.h"

using namespace ivorybill::phantom;
using glm::dvec3;

namespace {

constexpr double pi = std::numbers::pi;

Part make_part(const std::string& name, PartRole role, Primitive prim, int bone_id = 0, double shell = 0.0,
               bool pneumatic = false) {
  Part p;
  p.name = name;
  p.role = role;
  p.bone_id = bone_id;
  p.shell_mm = shell;
  p.pneumatic = pneumatic;
  p.primitives.push_back(prim);
  return p;
}

// A flesh ball with a pneumatic hollow bone, a solid bone, a pellet, a patagium sheet and a feather.
PartSet small_set() {
  std::vector<Part> parts;
  parts.push_back(make_part("flesh", PartRole::soft_tissue, make_sphere(dvec3(0, 0, 0), 10.0)));
  parts.push_back(make_part("hollow", PartRole::bone, make_sphere(dvec3(-4, 0, 0), 3.0), 1, 0.6, true));
  parts.push_back(make_part("marrow_bone", PartRole::bone, make_sphere(dvec3(4, 0, 0), 3.0), 2, 0.6, false));
  parts.push_back(make_part("pellet", PartRole::metal, make_sphere(dvec3(0, 6, 0), 1.0)));
  parts.push_back(make_part("sheet", PartRole::patagium,
                            make_round_triangle(dvec3(8, -2, -2), dvec3(20, -2, -2), dvec3(8, 8, 3), 0.5)));
  parts.push_back(make_part("vane", PartRole::feather,
                            make_round_triangle(dvec3(-8, -2, 7), dvec3(-22, -1, 6), dvec3(-8, 9, 8), 0.3)));
  return PartSet(std::move(parts));
}

}  // namespace

TEST(Model, LabelPriority) {
  const PartSet set = small_set();
  EXPECT_EQ(set.evaluate(dvec3(0, 0, 0)).tissue, Tissue::soft_tissue);
  EXPECT_EQ(set.evaluate(dvec3(-4, 0, 0)).tissue, Tissue::air);  // pneumatic cavity
  EXPECT_TRUE(set.evaluate(dvec3(-4, 0, 0)).inside_skin);
  EXPECT_EQ(set.evaluate(dvec3(4, 0, 0)).tissue, Tissue::soft_tissue);  // marrow
  const PointInfo shell = set.evaluate(dvec3(-4, 2.8, 0));
  EXPECT_EQ(shell.tissue, Tissue::bone);
  EXPECT_EQ(shell.bone_id, 1);
  EXPECT_EQ(set.evaluate(dvec3(0, 6, 0)).tissue, Tissue::metal);
  EXPECT_EQ(set.evaluate(dvec3(15, 0, -1)).tissue, Tissue::patagium);
  EXPECT_EQ(set.evaluate(dvec3(9, 0, -1)).tissue, Tissue::soft_tissue);  // the sheet inside the flesh
  EXPECT_EQ(set.evaluate(dvec3(-15, 2, 6.8)).tissue, Tissue::feather);
  EXPECT_FALSE(set.evaluate(dvec3(-15, 2, 6.8)).inside_skin);  // feathers are outside the skin surface
  EXPECT_EQ(set.evaluate(dvec3(0, 0, 30)).tissue, Tissue::air);
  EXPECT_NEAR(set.skin_distance(dvec3(0, 0, 12)), 2.0, 1e-12);
  EXPECT_NEAR(set.bone_distance(dvec3(-4, 0, 0)), 2.4, 1e-12);  // from the cavity centre to the shell
}

// Wherever prune() calls a ball uniform, every point of the ball has the label of the centre.
TEST(Model, PruneUniformBallsAreUniform) {
  const PartSet set = small_set();
  std::vector<int> all(set.parts().size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int uniform_balls = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const dvec3 c(u(rng) * 24, u(rng) * 14, u(rng) * 14);
    const double r = 0.2 + 2.0 * (u(rng) + 1.0);
    std::vector<int> kept;
    if (!set.prune(all, c, r, kept)) continue;
    ++uniform_balls;
    const PointInfo ref = set.evaluate(c);
    for (int s = 0; s < 20; ++s) {
      dvec3 d(u(rng), u(rng), u(rng));
      if (glm::length(d) > 1.0) continue;
      const PointInfo q = set.evaluate(c + r * d);
      ASSERT_EQ(q.tissue, ref.tissue);
      ASSERT_EQ(q.bone_id, ref.bone_id);
      // The kept parts alone give the same answer as all parts.
      ASSERT_EQ(set.evaluate(kept, c + r * d).tissue, ref.tissue);
    }
  }
  EXPECT_GT(uniform_balls, 500);
}

TEST(Model, OctreeVolumesMatchAnalyticVolumes) {
  const PartSet set = small_set();
  const TissueVolumes v = integrate_volumes(set, 2, VolumeIntegrationOptions{0.0625, 5});
  const double ball = 4.0 / 3.0 * pi;
  const double shell = ball * (27.0 - std::pow(2.4, 3));
  const double cavity = ball * std::pow(2.4, 3);
  const double pellet = ball;
  const Primitive sheet_prim = set.parts()[4].primitives[0];
  // Expected values of the parts that do not overlap others are analytic.
  EXPECT_NEAR(v.tissue[static_cast<int>(Tissue::bone)], 2.0 * shell, 0.002 * 2.0 * shell);
  EXPECT_NEAR(v.per_bone[1], 27.0 * ball, 0.002 * 27.0 * ball);  // ids cover cortex and cavity
  EXPECT_NEAR(v.tissue[static_cast<int>(Tissue::air)], cavity, 0.003 * cavity);  // pneumatic cavity
  EXPECT_NEAR(v.tissue[static_cast<int>(Tissue::metal)], pellet, 0.01 * pellet);
  EXPECT_NEAR(v.bone_enclosed, 2.0 * 27.0 * ball, 0.002 * 2.0 * 27.0 * ball);
  // The skin encloses the flesh ball and the part of the sheet outside it.
  const double flesh = 1000.0 * ball;
  EXPECT_GT(v.skin_enclosed, flesh);
  EXPECT_LT(v.skin_enclosed, flesh + analytic_volume(sheet_prim));
  EXPECT_NEAR(v.tissue[static_cast<int>(Tissue::soft_tissue)] + v.tissue[static_cast<int>(Tissue::bone)] +
                  v.tissue[static_cast<int>(Tissue::metal)] + v.tissue[static_cast<int>(Tissue::air)] +
                  v.tissue[static_cast<int>(Tissue::patagium)],
              v.skin_enclosed, 1e-6 * v.skin_enclosed);
  // The error estimate is of the right size: coarse and fine agree to a fraction of a percent.
  EXPECT_LT(std::abs(v.tissue_coarse[2] - v.tissue[2]), 0.01 * v.tissue[2]);
}
