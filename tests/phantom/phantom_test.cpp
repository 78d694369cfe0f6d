// The phantom on the tiny preset: label maps against the truth document, both poses of one rig,
// determinism, the truth round trip, optional feathers and metal, HU statistics and speed.
#include "phantom/phantom.h"

#include <chrono>
#include <cmath>
#include <map>
#include <memory>

#include <gtest/gtest.h>

#include "core/error.h"
#include "phantom_test_util.h"
#include "support/test_support.h"

using namespace ivorybill;
using namespace ivorybill::phantom;
using namespace ivorybill::phantom::testing;

namespace {

// Phantoms are built once per option set and shared by the tests.
const Phantom& cached(Preset preset, Pose pose, bool feathers = false, bool metal = false, std::uint64_t seed = 1) {
  static std::map<std::tuple<int, int, bool, bool, std::uint64_t>, std::unique_ptr<Phantom>> cache;
  auto key = std::make_tuple(static_cast<int>(preset), static_cast<int>(pose), feathers, metal, seed);
  auto& slot = cache[key];
  if (!slot) {
    PhantomOptions o;
    o.preset = preset;
    o.pose = pose;
    o.feathers = feathers;
    o.metal = metal;
    o.seed = seed;
    slot = std::make_unique<Phantom>(make_phantom(o));
  }
  return *slot;
}

const char* long_bones[] = {"humerus", "radius", "ulna", "carpometacarpus", "femur", "tibiotarsus", "tarsometatarsus"};

}  // namespace

TEST(PhantomOptions, ParseAndValidate) {
  EXPECT_EQ(parse_preset("tiny"), Preset::tiny);
  EXPECT_EQ(parse_preset("thesis"), Preset::thesis);
  EXPECT_EQ(parse_pose("spread"), Pose::spread);
  EXPECT_EQ(to_string(Preset::sample), "sample");
  EXPECT_EQ(to_string(Pose::tucked), "tucked");
  try {
    parse_preset("huge");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tiny, sample, medium, thesis"), std::string::npos);
  }
  EXPECT_THROW(parse_pose("open"), ConfigError);
  PhantomOptions o;
  EXPECT_EQ(o.validate(), "");
  o.noise_hu = -1.0;
  EXPECT_NE(o.validate(), "");
  EXPECT_THROW(make_phantom(o), ConfigError);
}

TEST(PhantomPresets, GridsFollowTheThesisScans) {
  const PresetSpec t = preset_spec(Preset::thesis, Pose::tucked);
  EXPECT_EQ(t.geometry.dims, (std::array<std::int64_t, 3>{1024, 1024, 515}));
  EXPECT_NEAR(t.geometry.spacing.x, 0.26, 1e-12);
  EXPECT_NEAR(t.geometry.spacing.z, 0.518, 1e-12);
  const PresetSpec s = preset_spec(Preset::thesis, Pose::spread);
  EXPECT_EQ(s.geometry.dims, (std::array<std::int64_t, 3>{1024, 1024, 273}));
  EXPECT_NEAR(s.geometry.spacing.x, 0.264, 1e-12);
  EXPECT_NEAR(s.geometry.spacing.z, 0.989, 1e-12);
  const PresetSpec m = preset_spec(Preset::sample, Pose::tucked);
  EXPECT_EQ(m.geometry.dims, (std::array<std::int64_t, 3>{256, 256, 160}));
  EXPECT_NEAR(m.geometry.spacing.x * 256, 0.26 * 1024, 1e-9);  // the same field
  // Centred: the middle of the grid is LPS (0, 0, 0).
  const glm::dvec3 c = m.geometry.index_to_physical(glm::dvec3(127.5, 127.5, 79.5));
  EXPECT_NEAR(glm::length(c), 0.0, 1e-9);
}

TEST(PhantomTiny, GridAndMaps) {
  const Phantom& ph = cached(Preset::tiny, Pose::tucked);
  EXPECT_TRUE(ph.ct.geometry.same_grid(ph.tissue.geometry));
  EXPECT_TRUE(ph.ct.geometry.same_grid(ph.bones.geometry));
  EXPECT_EQ(ph.ct.voxels.size(), static_cast<std::size_t>(ph.ct.geometry.voxel_count()));
  EXPECT_NE(ph.ct.geometry.spacing.x, ph.ct.geometry.spacing.z);  // anisotropic voxels
  // Every bone voxel has a bone id; ids also cover the cavities (air or marrow) inside bones.
  long long cavity = 0;
  for (std::size_t n = 0; n < ph.tissue.voxels.size(); ++n) {
    if (ph.tissue.voxels[n] == static_cast<std::uint8_t>(Tissue::bone)) {
      ASSERT_NE(ph.bones.voxels[n], 0);
    }
    if (ph.bones.voxels[n] != 0 && ph.tissue.voxels[n] != static_cast<std::uint8_t>(Tissue::bone)) ++cavity;
  }
  EXPECT_GT(cavity, 0);
  // The specimen sits inside the field with a margin of air on every face.
  const auto& g = ph.tissue.geometry;
  for (std::int64_t k = 0; k < g.dims[2]; k += g.dims[2] - 1)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) ASSERT_EQ(ph.tissue.at(i, j, k), 0);
}

TEST(PhantomTiny, LabelVolumesAgreeWithTruth) {
  for (Pose pose : {Pose::tucked, Pose::spread}) {
    const Phantom& ph = cached(Preset::tiny, pose);
    const VolumeAgreement soft = agreement(ph, Tissue::soft_tissue), bone = agreement(ph, Tissue::bone);
    const VolumeAgreement skin = skin_agreement(ph), patagium = agreement(ph, Tissue::patagium);
    EXPECT_LT(std::abs(soft.relative_error()), 0.01) << to_string(pose);
    EXPECT_LT(std::abs(bone.relative_error()), 0.01) << to_string(pose);
    EXPECT_LT(std::abs(skin.relative_error()), 0.01) << to_string(pose);
    // The 1.2 mm patagium is thinner than a tiny voxel: reported, held to 5%.
    EXPECT_LT(std::abs(patagium.relative_error()), 0.05) << to_string(pose);
    std::printf("[tiny %s] soft %+.2f%%  bone %+.2f%%  skin %+.2f%%  patagium %+.2f%%\n", to_string(pose).c_str(),
                100 * soft.relative_error(), 100 * bone.relative_error(), 100 * skin.relative_error(),
                100 * patagium.relative_error());
    // Integration error estimates are far below the 1% target.
    const auto& err = ph.truth["volumes"]["integration"]["estimated_error_mm3"];
    EXPECT_LT(err["bone"].get<double>(), 0.002 * bone.truth_mm3);
    EXPECT_LT(err["soft_tissue"].get<double>(), 0.002 * soft.truth_mm3);
  }
}

TEST(PhantomTiny, TruthVolumesDoNotDependOnPoseMoreThanThePatagiumChanges) {
  // Bone material is the same solid in both poses; soft tissue changes only where wing parts overlap.
  const Phantom& a = cached(Preset::tiny, Pose::tucked);
  const Phantom& b = cached(Preset::tiny, Pose::spread);
  const double ba = a.truth["volumes"]["bone_enclosed_mm3"].get<double>();
  const double bb = b.truth["volumes"]["bone_enclosed_mm3"].get<double>();
  EXPECT_NEAR(ba, bb, 0.01 * ba);
}

TEST(PhantomTiny, SameBoneLengthsInBothPoses) {
  const Phantom& a = cached(Preset::tiny, Pose::tucked);
  const Phantom& b = cached(Preset::tiny, Pose::spread);
  const SpecimenTruth ta = SpecimenTruth::from_json(a.truth), tb = SpecimenTruth::from_json(b.truth);
  ASSERT_EQ(ta.bones().size(), tb.bones().size());
  for (std::size_t i = 0; i < ta.bones().size(); ++i) {
    const BoneTruth& x = ta.bones()[i];
    if (x.distal_joint < 0) continue;
    // Truth: the same rig, so lengths agree to rounding; and they are joint-centre distances.
    EXPECT_NEAR(x.length_mm, tb.bones()[i].length_mm, 1e-9) << x.name;
    EXPECT_NEAR(x.length_mm, glm::length(ta.joints()[x.distal_joint].centre - ta.joints()[x.proximal_joint].centre),
                1e-9);
  }
  // docs/references.md (Gatesy & Middleton 1997, scaled): humerus, radius, carpometacarpus 66, 70, 37 mm; ulna
  // longer.
  EXPECT_NEAR(ta.bone_length("l_humerus"), 66.0, 1e-9);
  EXPECT_NEAR(ta.bone_length("r_radius"), 70.0, 1e-9);
  EXPECT_NEAR(ta.bone_length("l_carpometacarpus"), 37.0, 1e-9);
  EXPECT_GT(ta.bone_length("l_ulna"), ta.bone_length("l_radius"));
  // Measured from the bones label maps: moment lengths of the long bones agree across poses.
  for (const char* side : {"l_", "r_"})
    for (const char* name : long_bones) {
      const int id = ta.bone(std::string(side) + name).id;
      const double la = moment_length(a.bones, id), lb = moment_length(b.bones, id);
      std::printf("[tiny] %s%-16s moment length tucked %6.2f spread %6.2f (%+.2f%%)\n", side, name, la, lb,
                  100 * (lb - la) / la);
      // 1.66 x 2.67 mm voxels, and folded wing bones touching near the joints give some voxels to their
      // neighbour in the tucked pose; the sample preset is held to tighter limits.
      EXPECT_NEAR(la, lb, 0.04 * la) << side << name;
    }
}

TEST(PhantomTiny, JointCentresLieWhereBonesMeet) {
  const SpecimenTruth t = SpecimenTruth::from_json(cached(Preset::tiny, Pose::spread).truth);
  const auto bone_material = [&](int id, const glm::dvec3& p) {
    double d = 1e300;
    for (const auto& part : t.parts().parts())
      if (part.role == PartRole::bone && part.bone_id == id)
        d = std::min(d, Part::material_distance(part.distance(p), part.shell_mm));
    return d;
  };
  int checked = 0;
  for (const auto& b : t.bones()) {
    if (!b.long_bone) continue;
    for (int j : {b.proximal_joint, b.distal_joint}) {
      if (!t.joints()[j].articulation) continue;
      // Within 3.5 mm of the bone's material: at the articular end, not somewhere along the shaft.
      EXPECT_LT(bone_material(b.id, t.joints()[j].centre), 3.5) << b.name << " at " << t.joints()[j].name;
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
  // A hinge joint lies between its two bones: the elbow is near both humerus and radius.
  const glm::dvec3 elbow = t.joint_centre("l_elbow");
  double humerus_outer = 1e300;  // the elbow is the centre of the humeral condyles (in the cavity)
  for (const auto& part : t.parts().parts())
    if (part.bone_id == t.bone("l_humerus").id) humerus_outer = std::min(humerus_outer, part.distance(elbow));
  EXPECT_LT(humerus_outer, 0.0);
  EXPECT_LT(bone_material(t.bone("l_radius").id, elbow), 3.5);
  EXPECT_LT(bone_material(t.bone("l_ulna").id, elbow), 3.5);
}

TEST(PhantomTiny, Determinism) {
  const Phantom& a = cached(Preset::tiny, Pose::tucked, false, false, 1);
  PhantomOptions o;
  o.preset = Preset::tiny;
  o.seed = 1;
  const Phantom again = make_phantom(o);
  EXPECT_EQ(a.ct.voxels, again.ct.voxels);
  EXPECT_EQ(a.tissue.voxels, again.tissue.voxels);
  EXPECT_EQ(a.truth.dump(), again.truth.dump());
  const Phantom& other = cached(Preset::tiny, Pose::tucked, false, false, 2);
  EXPECT_NE(a.ct.voxels, other.ct.voxels);
  EXPECT_EQ(a.tissue.voxels, other.tissue.voxels);  // only the noise differs
  // The difference of two noise fields in soft tissue has std sqrt(2) * noise.
  double s = 0, s2 = 0;
  long long n = 0;
  for (std::size_t i = 0; i < a.ct.voxels.size(); ++i)
    if (a.tissue.voxels[i] == static_cast<std::uint8_t>(Tissue::soft_tissue)) {
      const double d = a.ct.voxels[i] - other.ct.voxels[i];
      s += d;
      s2 += d * d;
      ++n;
    }
  const double sd = std::sqrt(s2 / n - (s / n) * (s / n));
  EXPECT_NEAR(sd, std::sqrt(2.0) * 20.0, 2.0);
}

TEST(PhantomTiny, TruthRoundTripAndSkinSurface) {
  const Phantom& ph = cached(Preset::tiny, Pose::spread);
  const SpecimenTruth t = SpecimenTruth::from_json(nlohmann::json::parse(ph.truth.dump()));
  EXPECT_TRUE(t.scan_geometry().same_grid(ph.ct.geometry));
  EXPECT_EQ(t.joints().size(), ph.truth["joints"].size());
  // Along i, wherever the label changes between outside air and tissue inside the skin, the skin
  // surface crosses the segment between the two voxel centres: |sdf(midpoint)| <= half the spacing.
  const auto& g = ph.tissue.geometry;
  const auto in_skin = [](std::uint8_t l) {
    return l == static_cast<std::uint8_t>(Tissue::soft_tissue) || l == static_cast<std::uint8_t>(Tissue::bone) ||
           l == static_cast<std::uint8_t>(Tissue::patagium);
  };
  double worst = 0.0, sum = 0.0;
  long long n = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i + 1 < g.dims[0]; ++i) {
        const std::uint8_t a = ph.tissue.at(i, j, k), b = ph.tissue.at(i + 1, j, k);
        if (!((a == 0 && in_skin(b)) || (b == 0 && in_skin(a)))) continue;
        const glm::dvec3 pa = g.index_to_physical(glm::dvec3(i, j, k));
        const glm::dvec3 pb = g.index_to_physical(glm::dvec3(i + 1, j, k));
        const double da = t.skin_signed_distance(pa), db = t.skin_signed_distance(pb);
        if ((a == 0 ? da : db) < 0.0) continue;  // a pneumatic cavity (air inside the skin)
        ASSERT_LT(std::min(da, db), 0.0);
        ASSERT_GT(std::max(da, db), 0.0);
        const double dm = std::abs(t.skin_signed_distance(0.5 * (pa + pb)));
        worst = std::max(worst, dm);
        sum += dm;
        ++n;
      }
  ASSERT_GT(n, 1000);
  EXPECT_LE(worst, 0.5 * g.spacing.x + 1e-9);
  EXPECT_LT(sum / n, 0.3 * g.spacing.x);
  // Classification from the truth file reproduces the label map at voxel centres.
  for (std::size_t idx = 0; idx < ph.tissue.voxels.size(); idx += 997) {
    const std::int64_t i = idx % g.dims[0], j = (idx / g.dims[0]) % g.dims[1], k = idx / (g.dims[0] * g.dims[1]);
    const PointInfo info = t.classify(g.index_to_physical(glm::dvec3(i, j, k)));
    ASSERT_EQ(static_cast<int>(info.tissue), ph.tissue.voxels[idx]);
    ASSERT_EQ(info.bone_id, ph.bones.voxels[idx]);
  }
  // Errors name the field.
  nlohmann::json bad = ph.truth;
  bad["parts"][3].erase("primitives");
  try {
    SpecimenTruth::from_json(bad);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("parts[3]"), std::string::npos) << e.what();
  }
  bad = ph.truth;
  bad["format"] = "other";
  EXPECT_THROW(SpecimenTruth::from_json(bad), InvalidInputError);
}

TEST(PhantomTiny, FeathersAndMetalOnlyWhenAsked) {
  const Phantom& plain = cached(Preset::tiny, Pose::tucked);
  const auto c0 = label_counts(plain.tissue);
  EXPECT_EQ(c0[static_cast<int>(Tissue::feather)], 0);
  EXPECT_EQ(c0[static_cast<int>(Tissue::metal)], 0);
  EXPECT_FALSE(plain.truth["feathers"]["present"].get<bool>());
  EXPECT_FALSE(plain.truth["metal"]["present"].get<bool>());
  EXPECT_LT(*std::max_element(plain.ct.voxels.begin(), plain.ct.voxels.end()), 1400);

  const Phantom& full = cached(Preset::tiny, Pose::tucked, true, true);
  const auto c1 = label_counts(full.tissue);
  EXPECT_GT(c1[static_cast<int>(Tissue::feather)], 100);
  EXPECT_GE(c1[static_cast<int>(Tissue::metal)], 1);
  EXPECT_EQ(full.truth["feathers"]["list"].size(), 2u * 21u + 12u);
  ASSERT_TRUE(full.truth["metal"]["present"].get<bool>());
  // The pellet is in the left wing (LPS +x) and reaches the top of the HU range.
  const auto centre = full.truth["metal"]["centre_mm"];
  EXPECT_GT(centre[0].get<double>(), 20.0);
  const glm::dvec3 ic = full.ct.geometry.physical_to_index(
      glm::dvec3(centre[0].get<double>(), centre[1].get<double>(), centre[2].get<double>()));
  const auto& g = full.ct.geometry;
  const std::int64_t k = std::llround(ic.z);
  int max_hu = -2000, streak_voxels = 0;
  for (std::int64_t j = 0; j < g.dims[1]; ++j)
    for (std::int64_t i = 0; i < g.dims[0]; ++i) {
      const double r = glm::length(glm::dvec2(i - ic.x, j - ic.y) * glm::dvec2(g.spacing));
      max_hu = std::max<int>(max_hu, full.ct.at(i, j, k));
      // Streaks: strong deviations in air a few mm from the pellet that are not labelled metal.
      if (r > 6.0 && r < 20.0 && full.tissue.at(i, j, k) == 0 && std::abs(full.ct.at(i, j, k) + 1000) > 150) {
        ++streak_voxels;
        EXPECT_NE(full.tissue.at(i, j, k), static_cast<std::uint8_t>(Tissue::metal));
      }
    }
  // The 3.2 mm pellet is smaller than a tiny voxel (1.66 x 1.66 x 2.67 mm): partial volume and blur
  // dilute it, but it is still the brightest thing in the scan (bone stays near 1000 HU).
  EXPECT_GT(max_hu, 1300);
  EXPECT_GT(streak_voxels, 5);
  // Feathers sit outside the skin, so they are not part of the skin-enclosed volume, and the skin
  // volume is what it was without them (to the integration error).
  EXPECT_NEAR(full.truth["volumes"]["skin_enclosed_mm3"].get<double>(),
              plain.truth["volumes"]["skin_enclosed_mm3"].get<double>(),
              0.001 * plain.truth["volumes"]["skin_enclosed_mm3"].get<double>());
  const VolumeAgreement fe = agreement(full, Tissue::feather);
  std::printf("[tiny tucked, feathers] feather label %.0f mm3 vs truth %.0f mm3 (%+.1f%%)\n", fe.label_mm3,
              fe.truth_mm3, 100 * fe.relative_error());
}

TEST(PhantomTiny, HuStatisticsPerTissue) {
  const Phantom& ph = cached(Preset::tiny, Pose::tucked);
  const SpecimenTruth t = SpecimenTruth::from_json(ph.truth);
  const auto& g = ph.tissue.geometry;
  // Voxels deep inside a tissue (farther than the blur and partial volume reach) keep the nominal HU
  // plus noise.
  const double depth = 1.5 * glm::length(g.spacing);
  double s[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
  long long n[3] = {0, 0, 0};
  for (std::size_t idx = 0; idx < ph.tissue.voxels.size(); ++idx) {
    const std::uint8_t l = ph.tissue.voxels[idx];
    const std::int64_t i = idx % g.dims[0], j = (idx / g.dims[0]) % g.dims[1], k = idx / (g.dims[0] * g.dims[1]);
    int slot = -1;
    if (l == static_cast<std::uint8_t>(Tissue::air)) {
      if (idx % 11) continue;
      const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
      if (t.skin_signed_distance(p) < 40.0) continue;  // far outside: no clamping bias from blur
      slot = 0;
    } else if (l == static_cast<std::uint8_t>(Tissue::soft_tissue)) {
      if (idx % 5) continue;
      const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
      if (t.skin_signed_distance(p) > -depth || t.bone_signed_distance(p) < depth) continue;
      slot = 1;
    } else if (l == static_cast<std::uint8_t>(Tissue::bone)) {
      // Few tiny voxels lie deep in bone; 2.5 mm keeps those out of the partial-volume band (checked
      // more tightly on the sample preset).
      const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
      if (t.bone_signed_distance(p) > -2.5) continue;
      slot = 2;
    }
    if (slot < 0) continue;
    s[slot] += ph.ct.voxels[idx];
    s2[slot] += double(ph.ct.voxels[idx]) * ph.ct.voxels[idx];
    ++n[slot];
  }
  const double nominal[3] = {hu_air, hu_soft_tissue, hu_bone};
  for (int q = 0; q < 3; ++q) {
    ASSERT_GT(n[q], 20) << q;
    const double mean = s[q] / n[q], sd = std::sqrt(s2[q] / n[q] - mean * mean);
    std::printf("[tiny HU] %s: n %lld mean %.1f sd %.1f\n", q == 0 ? "air" : (q == 1 ? "soft" : "bone"), n[q], mean,
                sd);
    // Air is clamped at -1024 (1.2 sigma below -1000), which lifts its mean and narrows its spread.
    // Air: N(-1000, 20) clamped at -1024 has mean -998.9 and sd 18.0.
    if (q == 0) {
      EXPECT_NEAR(mean, -998.9, 0.5);
      EXPECT_NEAR(sd, 18.0, 0.5);
    } else if (q == 1) {
      EXPECT_NEAR(mean, nominal[q], 1.5);
      EXPECT_NEAR(sd, 20.0, 1.5);
    } else {
      EXPECT_NEAR(mean, nominal[q], 60.0);
      EXPECT_LT(sd, 60.0);
    }
  }
}

TEST(PhantomTiny, QuickEnoughForTests) {
  cached(Preset::tiny, Pose::tucked);  // thread pools warmed up
  PhantomOptions o;
  o.preset = Preset::tiny;
  o.seed = 9;
  const auto t0 = std::chrono::steady_clock::now();
  const Phantom ph = make_phantom(o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[tiny] make_phantom %.3f s\n", s);
  // A guard against a hang or an accidental O(n^2), not a benchmark: measured 0.64 s alone and 5.3 s beside two
  // builds on a shared machine.
  EXPECT_LT(s, ivorybill::testing::time_limit(10.0));
}

TEST(PhantomTiny, ProgressAndCancel) {
  PhantomOptions o;
  o.preset = Preset::tiny;
  double last = -1.0;
  bool monotone = true;
  make_phantom(o, [&](std::string_view, double f) {
    if (f + 1e-12 < last) monotone = false;
    last = f;
    return true;
  });
  EXPECT_TRUE(monotone);
  EXPECT_DOUBLE_EQ(last, 1.0);
  EXPECT_THROW(make_phantom(o, [](std::string_view, double f) { return f < 0.5; }), CancelledError);
}
