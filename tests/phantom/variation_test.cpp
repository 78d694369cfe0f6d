// The phantom family: drawing, ranges and their messages, joint spaces as asked, the varied anatomy in the
// truth and in the label maps, and the default variation being the bundled specimen.
#include "phantom/variation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"
#include "phantom/joint_space.h"
#include "phantom/phantom.h"

using namespace ivorybill;
using namespace ivorybill::phantom;

namespace {

Specimen specimen(const Variation& v, Pose pose = Pose::tucked) {
  SpecimenOptions o;
  o.pose = pose;
  o.variation = v;
  return build_specimen(o);
}

// The recorded gap between two bones at a joint, mm.
double space(const Specimen& sp, const std::string& proximal, const std::string& distal) {
  for (const auto& js : sp.joint_spaces)
    if (js.proximal_bone == proximal && js.distal_bone == distal) return js.gap_mm;
  throw std::runtime_error("no joint space " + proximal + "/" + distal);
}

const BoneTruth& bone(const Specimen& sp, const std::string& name) {
  for (const auto& b : sp.bones)
    if (b.name == name) return b;
  throw std::runtime_error("no bone " + name);
}

}  // namespace

TEST(Variation, SameSeedSameVariantAndEveryDrawWithinItsRanges) {
  EXPECT_EQ(draw_variation(7, Pose::tucked).to_json(), draw_variation(7, Pose::tucked).to_json());
  EXPECT_NE(draw_variation(7, Pose::tucked).to_json(), draw_variation(8, Pose::tucked).to_json());
  int asymmetric = 0, fused = 0, contact = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const Variation v = draw_variation(seed, Pose::tucked);
    ASSERT_EQ(v.validate(), "") << "seed " << seed;
    asymmetric += v.asymmetric_pose(Pose::tucked);
    fused += v.fused_forearm;
    contact += *v.joint_space_mm == 0.0;
    EXPECT_GE(*v.voxel_mm, VariationRanges::min_voxel_mm);
    EXPECT_LE(*v.voxel_mm, VariationRanges::max_voxel_mm);
  }
  // One in three, one in four, one in four: 200 draws land within a few sigma of it.
  EXPECT_NEAR(asymmetric, 67, 20);
  EXPECT_NEAR(fused, 50, 20);
  EXPECT_NEAR(contact, 50, 20);
}

TEST(Variation, JsonRoundTripAndOutOfRangeFieldsNamed) {
  const Variation v = draw_variation(3, Pose::spread, 0.8, 1.0);
  EXPECT_EQ(Variation::from_json(v.to_json(), "v.json").to_json(), v.to_json());
  auto message = [](const nlohmann::json& j) {
    try {
      Variation::from_json(j, "v.json");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({{"left_wing", {{"humerus_scale", 1.5}}}}),
            "v.json: left_wing.humerus_scale = 1.5 is outside 0.8 ... 1.2");
  EXPECT_EQ(message({{"joint_space_mm", 0.9}}), "v.json: joint_space_mm = 0.9 is outside 0 ... 0.5 mm");
  EXPECT_EQ(message({{"voxel_mm", 0.1}}), "v.json: voxel_mm = 0.1 is outside 0.3 ... 1.2 mm");
  EXPECT_EQ(message({{"size_scale", "big"}}), "v.json: size_scale must be a number (got \"big\")");
  EXPECT_NE(message({{"interior", "spongy"}}).find("as_built, hollow, marrow, solid"), std::string::npos);
  EXPECT_NE(message({{"right_wing", {{"pose", "open"}}}}).find("tucked, spread"), std::string::npos);
  EXPECT_THROW(draw_variation(0, Pose::tucked), ConfigError);
  EXPECT_THROW(draw_variation(1, Pose::tucked, 0.2, 1.0), ConfigError);
  PhantomOptions o;
  o.variation.bone_hu = 5000;
  EXPECT_NE(o.validate().find("bone_hu = 5000 is outside 600 ... 1600"), std::string::npos);
  EXPECT_THROW(make_phantom(o), ConfigError);
}

TEST(Variation, JointSpacesAreTheAskedGap) {
  for (double wanted : {0.0, 0.1, 0.3, 0.5}) {
    Variation v;
    v.joint_space_mm = wanted;
    const Specimen sp = specimen(v);
    const double target = wanted > 0.0 ? wanted : -0.2;  // none: the articular ends overlap by 0.2 mm
    for (const char* s : {"l_", "r_"}) {
      const std::string side = s;
      EXPECT_NEAR(space(sp, side + "humerus", side + "coracoid"), target, 0.02) << wanted;
      EXPECT_NEAR(space(sp, side + "humerus", side + "scapula"), target, 0.02) << wanted;
      EXPECT_NEAR(space(sp, side + "humerus", side + "radius"), target, 0.02) << wanted;
      EXPECT_GE(space(sp, side + "humerus", side + "ulna"), target - 0.02) << wanted;
      // The wrist: the nearer of the two forearm bones is at the gap.
      const double wrist = std::min(space(sp, side + "radius", side + "carpometacarpus"),
                                    space(sp, side + "ulna", side + "carpometacarpus"));
      EXPECT_NEAR(wrist, target, 0.02) << wanted;
    }
  }
}

TEST(Variation, GapBetweenSpheresIsExact) {
  const double g = gap_between({make_sphere({0, 0, 0}, 2.0)}, {make_sphere({5, 0, 0}, 1.5)});
  EXPECT_NEAR(g, 1.5, 0.005);
  const double overlap = gap_between({make_sphere({0, 0, 0}, 2.0)}, {make_round_cone({3, 0, 0}, {10, 0, 0}, 1.4, 1.0)});
  EXPECT_NEAR(overlap, -0.4, 0.01);
}

TEST(Variation, ProportionsInteriorAndPoseReachTheTruth) {
  Variation v;
  v.left_wing.humerus_scale = 1.2;
  v.right_wing.humerus_scale = 0.8;
  v.left_leg.tibiotarsus_scale = 0.9;
  v.interior = BoneInterior::solid;
  v.right_wing.pose = Pose::spread;
  const Specimen sp = specimen(v);
  EXPECT_NEAR(bone(sp, "l_humerus").length_mm, 66.0 * 1.2, 1e-9);
  EXPECT_NEAR(bone(sp, "r_humerus").length_mm, 66.0 * 0.8, 1e-9);
  EXPECT_NEAR(bone(sp, "l_tibiotarsus").length_mm, 58.0 * 0.9, 1e-9);
  EXPECT_NEAR(bone(sp, "l_radius").length_mm, 70.0, 1e-9);
  for (const char* name : {"l_humerus", "r_ulna", "l_femur"}) EXPECT_EQ(bone(sp, name).cortical_mm, 0.0) << name;
  EXPECT_TRUE(v.asymmetric_pose(Pose::tucked));
  // The spread right wing's wrist lies far from its shoulder, the tucked left one's folded back near it.
  auto joint = [&](const std::string& name) {
    for (const auto& j : sp.joints)
      if (j.name == name) return j.centre;
    throw std::runtime_error(name);
  };
  const double left_reach = glm::length(joint("l_wrist") - joint("l_shoulder"));
  const double right_reach = glm::length(joint("r_wrist") - joint("r_shoulder"));
  EXPECT_GT(right_reach, left_reach + 40.0) << left_reach << " " << right_reach;

  Variation hollow;
  hollow.interior = BoneInterior::hollow;
  hollow.cortex_scale = 1.2;
  const Specimen sh = specimen(hollow);
  EXPECT_TRUE(bone(sh, "l_radius").pneumatic);
  EXPECT_NEAR(bone(sh, "l_radius").cortical_mm, 0.5 * 1.2, 1e-12);
}

TEST(Variation, TheDefaultIsTheBundledSpecimen) {
  SpecimenOptions o;
  const Specimen a = build_specimen(o);
  o.variation = Variation::from_json(nlohmann::json::object(), "empty");
  const Specimen b = build_specimen(o);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i)
    for (std::size_t k = 0; k < a.parts[i].primitives.size(); ++k)
      EXPECT_EQ(to_json(a.parts[i].primitives[k]), to_json(b.parts[i].primitives[k])) << a.parts[i].name;
}

TEST(Variation, AVariantWithItsOwnVoxelSizeIsFramedAndLabelled) {
  PhantomOptions o;
  o.preset = Preset::tiny;
  o.variation = draw_variation(11, Pose::tucked, 1.1, 1.2);
  o.variation.fused_forearm = true;
  const Phantom ph = make_phantom(o);
  const auto& g = ph.ct.geometry;
  EXPECT_NEAR(g.spacing.x, *o.variation.voxel_mm, 1e-12);
  EXPECT_NEAR(g.spacing.z, *o.variation.voxel_mm * o.variation.slice_ratio, 1e-12);
  EXPECT_EQ(ph.truth.at("variation").at("seed").get<std::uint64_t>(), 11u);
  EXPECT_EQ(ph.truth.at("joint_spaces").size(), 12u);
  // Bone voxels read the variant's bone density where the bone is thick (solid or thick-walled).
  std::int64_t bone_voxels = 0;
  for (std::size_t n = 0; n < ph.tissue.voxels.size(); ++n) bone_voxels += ph.tissue.voxels[n] == 2;
  EXPECT_GT(bone_voxels, 1000);
  // The framing leaves every specimen voxel inside the grid: the border planes are air.
  std::int64_t border_non_air = 0;
  for (std::int64_t j = 0; j < g.dims[1]; ++j)
    for (std::int64_t i = 0; i < g.dims[0]; ++i) border_non_air += ph.tissue.voxels[g.linear_index(i, j, 0)] != 0;
  EXPECT_EQ(border_non_air, 0);
}
