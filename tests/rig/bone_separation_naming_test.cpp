// Naming rules on a skeleton described by numbers: each bone a rod (two end points in body coordinates,
// anterior/left/dorsal mm) with a volume, laid out like the phantom's tucked pose.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "rig/bone_naming.h"
#include "rig/bone_separation.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

struct Rod {
  std::string name;
  dvec3 a, b;
  double volume;
  double breadth = 0.0;  // PieceFeatures::breadth_mm (0: no shape test)
};

std::vector<Rod> skeleton() {
  std::vector<Rod> r = {
      {"skull", {70, 0, 58}, {100, 0, 52}, 2000},      {"thoracic_spine", {-20, 0, 14}, {38, 0, 19}, 1900},
      {"synsacrum", {-50, 0, 14}, {-22, 0, 14}, 1800}, {"pygostyle", {-61, 0, 14}, {-71, 0, 13}, 100},
      {"sternum", {-30, 0, -17}, {22, 0, -17}, 3000},  {"furcula", {42, 0, -10}, {40, 0, 5}, 150},
  };
  const dvec3 neck[6] = {{40, 0, 18}, {46, 0, 28}, {49, 0, 39}, {54, 0, 48}, {61, 0, 54}, {69, 0, 57}};
  for (int i = 0; i < 5; ++i) {
    const dvec3 d = glm::normalize(neck[i + 1] - neck[i]);
    r.push_back({"cervical_" + std::to_string(i + 1), neck[i] + 1.2 * d, neck[i + 1] - 1.2 * d, 50});
  }
  for (int s : {1, -1}) {
    const std::string p = s > 0 ? "l_" : "r_";
    auto m = [s](double a, double l, double d) { return dvec3(a, s * l, d); };
    const std::vector<Rod> side = {
        {p + "coracoid", m(30, 15, 9), m(27, 9, -16), 300},
        {p + "scapula", m(29, 15, 17), m(-22, 12, 23), 180},
        {p + "humerus", m(32, 22, 14), m(-30, 30, 6), 1200},
        {p + "ulna", m(-30, 33, 6), m(30, 37, 4), 500},
        {p + "radius", m(-29, 27, 6), m(30, 31, 4), 300},
        {p + "carpometacarpus", m(33, 35, 4), m(0, 39, 2), 200},
        {p + "major_digit", m(-2, 39, 2), m(-20, 41, 1), 30},
        {p + "alular_digit", m(31, 30, 3), m(23, 28, 3), 7},
        {p + "femur", m(-32, 13, 0), m(-11, 19, -30), 450},
        {p + "tibiotarsus", m(-12, 19, -32), m(-47, 22, -75), 500},
        {p + "tarsometatarsus", m(-47, 22, -77), m(-34, 22, -102), 200},
        {p + "toe_1", m(-35, 28, -104), m(-37, 35, -104), 15},
        {p + "toe_2", m(-31, 20, -104), m(-15, 14, -106), 29},
        {p + "toe_3", m(-31, 22, -104), m(-10, 22, -106), 39},
        {p + "toe_4", m(-31, 25, -104), m(-12, 31, -106), 29},
    };
    r.insert(r.end(), side.begin(), side.end());
  }
  return r;
}

// The rod named `name` in `rods` (end() when none).
std::vector<Rod>::iterator rod_named(std::vector<Rod>& rods, const std::string& name) {
  return std::find_if(rods.begin(), rods.end(), [&](const Rod& r) { return r.name == name; });
}

double segment_gap(const Rod& x, const Rod& y, double rx, double ry) {
  double best = 1e300;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j)
      best = std::min(best, glm::length(glm::mix(x.a, x.b, i / 40.0) - glm::mix(y.a, y.b, j / 40.0)));
  return std::max(0.0, best - rx - ry);
}

// `cut_at_bend`: the rods that are parts of a bend cut (PieceFeatures::cut_at_bend).
BoneNaming name_rods(const std::vector<Rod>& rods, const std::map<std::string, std::string>& fixed = {},
                     const BoneNamingOptions& options = {}, const std::set<std::string>& cut_at_bend = {}) {
  std::vector<PieceFeatures> f(rods.size());
  std::vector<double> radius(rods.size());
  for (std::size_t i = 0; i < rods.size(); ++i) {
    const double len = glm::length(rods[i].b - rods[i].a);
    f[i].volume_mm3 = rods[i].volume;
    f[i].body = 0.5 * (rods[i].a + rods[i].b);
    f[i].axis_body = (rods[i].b - rods[i].a) / len;
    f[i].length_mm = len;
    f[i].breadth_mm = rods[i].breadth;
    if (auto it = fixed.find(rods[i].name); it != fixed.end()) f[i].fixed_name = it->second;
    f[i].cut_at_bend = cut_at_bend.contains(rods[i].name);
    radius[i] = std::sqrt(rods[i].volume / (3.14159 * len));
  }
  std::vector<std::vector<double>> gap(rods.size(), std::vector<double>(rods.size(), 0.0));
  for (std::size_t i = 0; i < rods.size(); ++i)
    for (std::size_t j = i + 1; j < rods.size(); ++j)
      gap[i][j] = gap[j][i] = segment_gap(rods[i], rods[j], radius[i], radius[j]);
  return name_bone_pieces(f, gap, 190.0, options);
}

TEST(BoneNaming, NamesEveryBoneOfACompleteSkeleton) {
  const auto rods = skeleton();
  ASSERT_EQ(rods.size(), expected_bone_names().size());
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i) EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
  EXPECT_TRUE(n.missing.empty()) << n.missing.front();
}

TEST(BoneNaming, AMissingHumerusStopsTheWingChainWithReasons) {
  auto rods = skeleton();
  rods.erase(rod_named(rods, "l_humerus"));
  const BoneNaming n = name_rods(rods);
  const auto has = [&](const std::string& prefix) {
    return std::any_of(n.missing.begin(), n.missing.end(),
                       [&](const std::string& m) { return m.rfind(prefix, 0) == 0; });
  };
  EXPECT_TRUE(has("l_humerus: no piece within 8 mm of the shoulder")) << n.missing.front();
  EXPECT_TRUE(has("l_ulna: the wing chain stops before it: no humerus"));
  EXPECT_TRUE(has("l_carpometacarpus: the wing chain stops before it"));
  for (std::size_t i = 0; i < rods.size(); ++i) {
    if (rods[i].name.rfind("l_", 0) == 0 && rods[i].name != "l_ulna" && rods[i].name != "l_radius" &&
        rods[i].name.find("digit") == std::string::npos && rods[i].name != "l_carpometacarpus") {
      EXPECT_EQ(n.names[i], rods[i].name);
    }
    if (rods[i].name == "l_ulna" || rods[i].name == "l_carpometacarpus") {
      EXPECT_EQ(n.names[i], "") << n.reasons[i];
    }
    if (rods[i].name.rfind("r_", 0) == 0) {
      EXPECT_EQ(n.names[i], rods[i].name);
    }
  }
}

// A leg whose tarsometatarsus and toes are absent: the chain stops at the tibiotarsus and says so for each bone
// beyond it.
TEST(BoneNaming, AMissingTarsometatarsusIsListedWithItsReason) {
  auto rods = skeleton();
  rods.erase(
      std::remove_if(rods.begin(), rods.end(),
                     [](const Rod& r) { return r.name == "l_tarsometatarsus" || r.name.rfind("l_toe_", 0) == 0; }),
      rods.end());
  const BoneNaming n = name_rods(rods);
  const auto has = [&](const std::string& prefix) {
    return std::any_of(n.missing.begin(), n.missing.end(),
                       [&](const std::string& m) { return m.rfind(prefix, 0) == 0; });
  };
  EXPECT_TRUE(has("l_tarsometatarsus: no piece within 8 mm of the tibiotarsus")) << ::testing::PrintToString(n.missing);
  EXPECT_TRUE(has("l_toe_1: the leg chain stops before it: no tarsometatarsus"));
  EXPECT_EQ(n.missing.size(), 5u) << ::testing::PrintToString(n.missing);
}

// Found on the phantom family: at coarse voxels a thin forearm's cortex falls apart, and the two pieces nearest
// the elbow were often fragments of the humerus, coracoid or hand (16 of 22 such names wrong). Two fragments are
// not told apart; a fragment beside a whole forearm bone still is (a radius broken short beside its ulna).
TEST(BoneNaming, TwoFragmentsAtTheElbowAreNotNamedRadiusAndUlna) {
  auto rods = skeleton();
  const auto rod = [&](const std::string& name) -> Rod& { return *rod_named(rods, name); };
  auto m = [](double a, double l, double d) { return dvec3(a, l, d); };
  rod("l_ulna").b = m(-22, 34, 6);  // 8 mm of the ulna's 60, 0.04 of the body
  rod("l_ulna").volume = 60;
  rod("l_radius").b = m(-23, 28, 6);
  rod("l_radius").volume = 30;
  const BoneNaming n = name_rods(rods);
  const auto has = [&](const std::string& prefix) {
    return std::any_of(n.missing.begin(), n.missing.end(),
                       [&](const std::string& x) { return x.rfind(prefix, 0) == 0; });
  };
  for (std::size_t i = 0; i < rods.size(); ++i)
    if (rods[i].name == "l_ulna" || rods[i].name == "l_radius") {
      EXPECT_EQ(n.names[i], "") << n.reasons[i];
      EXPECT_NE(n.reasons[i].find("one of two fragments at the elbow"), std::string::npos) << n.reasons[i];
    }
  EXPECT_TRUE(has("l_radius: two fragments at the elbow (humerus)")) << ::testing::PrintToString(n.missing);
  EXPECT_TRUE(has("l_ulna: two fragments at the elbow (humerus)")) << ::testing::PrintToString(n.missing);
  // The ulna whole again: the radius's fragment beside it is named.
  rods = skeleton();
  rod("l_radius").b = m(-23, 28, 6);
  rod("l_radius").volume = 30;
  const BoneNaming whole = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i)
    if (rods[i].name == "l_ulna" || rods[i].name == "l_radius") {
      EXPECT_EQ(whole.names[i], rods[i].name);
    }
}

TEST(BoneNaming, MergedNeckVertebraeAreReportedNotGuessed) {
  auto rods = skeleton();
  // cervical_2 and cervical_3 as one piece.
  auto c2 = rod_named(rods, "cervical_2");
  auto c3 = c2 + 1;
  c2->b = c3->b;
  c2->volume += c3->volume;
  rods.erase(c3);
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i)
    if (rods[i].name.rfind("cervical_", 0) == 0) {
      EXPECT_EQ(n.names[i], "");
      EXPECT_NE(n.reasons[i].find("neck splits into 4 pieces and 5 cervical vertebrae are expected"), std::string::npos)
          << n.reasons[i];
    }
  EXPECT_EQ(std::count_if(n.missing.begin(), n.missing.end(),
                          [](const std::string& m) { return m.rfind("cervical_", 0) == 0; }),
            5);
}

TEST(BoneNaming, LandmarkNamesAreKeptAndTakenOutOfTheRules) {
  auto rods = skeleton();
  // The user's landmarks call the left ulna and radius the other way round: trusted over the rule.
  const BoneNaming n = name_rods(rods, {{"l_ulna", "l_radius"}, {"l_radius", "l_ulna"}});
  for (std::size_t i = 0; i < rods.size(); ++i) {
    if (rods[i].name == "l_ulna") {
      EXPECT_EQ(n.names[i], "l_radius");
    }
    if (rods[i].name == "l_radius") {
      EXPECT_EQ(n.names[i], "l_ulna");
    }
    if (rods[i].name == "l_carpometacarpus") {
      EXPECT_EQ(n.names[i], "l_carpometacarpus");
    }
  }
}

// The radius lies on the forearm's leading edge, on the shoulder's side while the elbow is bent: told by where it
// lies, not by its thickness, which a thin cortex at coarse voxels can turn round (over the phantom family, 9 of
// the radius's and ulna's names were swapped when told by thickness).
TEST(BoneNaming, TheRadiusIsThePieceOnTheShouldersSideOfTheForearmEvenWhenThicker) {
  auto rods = skeleton();
  const auto rod = [&](const std::string& name) -> Rod& { return *rod_named(rods, name); };
  rod("l_radius").volume = 700;  // thicker than the ulna's 500
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i)
    if (rods[i].name == "l_radius" || rods[i].name == "l_ulna") {
      EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
      EXPECT_NE(n.reasons[i].find("edge"), std::string::npos) << n.reasons[i];
    }
}

// A forearm in one piece (the radius and ulna touching along their shafts at the scan's resolution, or fused): the
// piece at the elbow is the radioulna, never the radius or the ulna alone, and the hand is still found beyond it.
TEST(BoneNaming, AForearmInOnePieceIsTheRadioulnaAndTheHandLiesBeyondIt) {
  auto rods = skeleton();
  const auto radius = rod_named(rods, "l_radius");
  auto& ulna = *rod_named(rods, "l_ulna");
  ulna = {"l_radioulna", glm::mix(ulna.a, radius->a, 0.4), glm::mix(ulna.b, radius->b, 0.4), 800};
  rods.erase(radius);
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i) EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
  const Rod& one = *rod_named(rods, "l_radioulna");
  const std::size_t at = static_cast<std::size_t>(&one - rods.data());
  EXPECT_NE(n.reasons[at].find("radius and ulna not told apart"), std::string::npos) << n.reasons[at];
  for (const char* bone : {"l_radius: one piece at the elbow", "l_ulna: one piece at the elbow"})
    EXPECT_TRUE(std::any_of(n.missing.begin(), n.missing.end(), [&](const std::string& m) {
      return m.rfind(bone, 0) == 0 && m.find("(l_radioulna)") != std::string::npos;
    })) << ::testing::PrintToString(n.missing);
  EXPECT_EQ(n.missing.size(), 2u) << ::testing::PrintToString(n.missing);
}

// A piece touching the humerus at its head (a coracoid or scapula fragment) is no forearm bone, though it lies
// farther from the girdle's centre than the humerus's: without the radius at the elbow, it used to be named radius.
TEST(BoneNaming, APieceAtTheHumeralHeadIsNotTakenForAForearmBone) {
  auto rods = skeleton();
  rods.erase(rod_named(rods, "l_radius"));
  rods.push_back({"head_fragment", {36, 28, 16}, {40, 30, 17}, 40});
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i)
    if (rods[i].name == "head_fragment") {
      EXPECT_EQ(n.names[i], "") << n.reasons[i];
    }
  EXPECT_TRUE(std::any_of(n.missing.begin(), n.missing.end(), [](const std::string& x) {
    return x.rfind("l_radius: one piece at the elbow", 0) == 0;
  })) << ::testing::PrintToString(n.missing);
}

// The thin shafts of the forearm break where they narrow: the ulna's distal third is a piece of its own,
// touching the rest (no joint gap). It is joined to the ulna, and the hand is still found beyond it — before,
// the chain took such a piece for the carpometacarpus, and the real hand's neighbours for the digits.
TEST(BoneNaming, ForearmFragmentsAreJoinedToTheirBoneAndTheHandLiesBeyond) {
  auto rods = skeleton();
  auto ulna = rod_named(rods, "l_ulna");
  const dvec3 cut = glm::mix(ulna->a, ulna->b, 0.65);
  Rod distal{"l_ulna (distal fragment)", cut, ulna->b, 0.35 * ulna->volume};
  ulna->b = cut;
  ulna->volume *= 0.65;
  rods.push_back(distal);
  // The rods' folded hand lies against the ulna's shaft and their alula against the radius's end (gap 0);
  // the sample phantom's hand is a voxel clear of the forearm (its alula, 7 voxels, below the resolution).
  // Here likewise: the hands are moved 3 mm forward and 5 mm outward, and the left alula is left out.
  rods.erase(rod_named(rods, "l_alular_digit"));
  for (auto& r : rods)
    if (r.name.find("carpometacarpus") != std::string::npos || r.name.find("digit") != std::string::npos) {
      const dvec3 shift(3.0, r.name[0] == 'l' ? 5.0 : -5.0, 0.0);
      r.a += shift, r.b += shift;
    }
  BoneNamingOptions o;
  o.touch_mm = 0.3;  // the split parts touch (gap 0); every joint of the skeleton leaves a wider gap
  const BoneNaming n = name_rods(rods, {}, o);
  for (std::size_t i = 0; i + 1 < rods.size(); ++i) EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
  EXPECT_EQ(n.names.back(), "");
  EXPECT_EQ(n.part_of.back(), "l_ulna") << n.reasons.back();
  EXPECT_NE(n.reasons.back().find("fragment of l_ulna"), std::string::npos) << n.reasons.back();
  ASSERT_EQ(n.missing.size(), 1u);
  EXPECT_EQ(n.missing[0].rfind("l_alular_digit: no piece", 0), 0u) << n.missing[0];
  for (std::size_t i = 0; i + 1 < rods.size(); ++i) EXPECT_EQ(n.part_of[i], "") << rods[i].name;
}

// The humerus's condyles cut off at a tucked elbow (a bend cut, or a constriction above them) touch the humerus and
// lie on its axis: they join the humerus, and the radius and ulna are the forearm's rods. Before, the condyles were the
// nearest piece at the elbow and took the ulna's name.
TEST(BoneNaming, TheHumerusCondylesCutOffAtTheElbowJoinTheHumerus) {
  auto rods = skeleton();
  auto humerus = rod_named(rods, "l_humerus");
  const dvec3 cut = glm::mix(humerus->a, humerus->b, 0.85);
  Rod condyles{"l_humerus (condyles)", cut, humerus->b, 0.15 * humerus->volume};
  humerus->b = cut;
  humerus->volume *= 0.85;
  rods.push_back(condyles);
  BoneNamingOptions o;
  o.touch_mm = 0.3;
  const BoneNaming n = name_rods(rods, {}, o);
  // (The rods' folded hand touches the forearm, so at this touch_mm it is a forearm fragment: see above.)
  for (std::size_t i = 0; i + 1 < rods.size(); ++i)
    if (rods[i].name == "l_humerus" || rods[i].name == "l_radius" || rods[i].name == "l_ulna") {
      EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
    }
  EXPECT_EQ(n.names.back(), "");
  EXPECT_EQ(n.part_of.back(), "l_humerus") << n.reasons.back();
  EXPECT_NE(n.reasons.back().find("fragment of l_humerus"), std::string::npos) << n.reasons.back();
}

// The folded hand touching the forearm (the rods' hands lie against the ulna's shaft) is a fragment of the forearm,
// unless a bend cut parted them: then it is the hand, and the wrist lies between them.
TEST(BoneNaming, AHandCutFromTheForearmAtABendIsTheHand) {
  const auto rods = skeleton();
  BoneNamingOptions o;
  o.touch_mm = 0.3;
  const auto name_of = [&](const BoneNaming& n, const std::string& rod) {
    for (std::size_t i = 0; i < rods.size(); ++i)
      if (rods[i].name == rod) return n.names[i] + "|" + n.part_of[i];
    return std::string("?");
  };
  const BoneNaming touching = name_rods(rods, {}, o);
  EXPECT_EQ(name_of(touching, "l_carpometacarpus"), "|l_ulna");
  const BoneNaming cut = name_rods(rods, {}, o, {"l_ulna", "l_radius", "l_carpometacarpus"});
  EXPECT_EQ(name_of(cut, "l_carpometacarpus"), "l_carpometacarpus|");
  EXPECT_EQ(name_of(cut, "l_ulna"), "l_ulna|");
  EXPECT_EQ(name_of(cut, "l_radius"), "l_radius|");
}

// A hand touching the forearm's end (a joint space below the voxel size) whose axis turns off the forearm at the wrist
// is the hand, though no bend cut parted them; a piece as turned but too short for a whole carpometacarpus (an alula,
// a condyle) is still a forearm fragment, and so is the rods' hand folded flat along the ulna (see above).
TEST(BoneNaming, AHandTurnedOffTheForearmAtTheWristIsTheHandThoughItTouches) {
  BoneNamingOptions o;
  o.touch_mm = 0.3;
  const auto hand_at_wrist = [&](double length) {
    auto rods = skeleton();
    auto ulna = rod_named(rods, "l_ulna");
    const dvec3 along = glm::normalize(ulna->b - ulna->a), out(0.0, 1.0, 0.0);
    const double turn = 50.0 * 3.14159265358979 / 180.0;  // the wrist bent 130 deg: the hand's axis 50 deg off
    auto cmc = rod_named(rods, "l_carpometacarpus");
    cmc->a = ulna->b;
    cmc->b = ulna->b + length * (std::cos(turn) * -along + std::sin(turn) * out);
    cmc->volume = 200.0 * length / 35.0;
    auto digit = rod_named(rods, "l_major_digit");
    digit->a = cmc->b + 2.0 * out;
    digit->b = digit->a + 15.0 * out;
    const BoneNaming n = name_rods(rods, {}, o);
    const auto i = static_cast<std::size_t>(cmc - rods.begin());
    return n.names[i] + "|" + n.part_of[i] + "|" + n.reasons[i];
  };
  EXPECT_EQ(hand_at_wrist(35.0).rfind("l_carpometacarpus||", 0), 0u) << hand_at_wrist(35.0);
  EXPECT_EQ(hand_at_wrist(12.0).rfind("|l_ulna|fragment of l_ulna", 0), 0u) << hand_at_wrist(12.0);
}

// A piece beyond the forearm's end and in line with it (a distal fragment of the ulna split off with a gap) is nearer
// to the wrist than the folded hand, which lies beside the forearm: it is passed over with its reason, and the hand
// is named. Before, the fragment took the hand's name and the wrist was placed on it.
TEST(BoneNaming, APieceInLineBeyondTheForearmIsNotTakenForTheHand) {
  auto rods = skeleton();
  // The hand a few mm clear of the forearm and the alula left out, as in the test above.
  rods.erase(rod_named(rods, "l_alular_digit"));
  for (const char* name : {"l_carpometacarpus", "l_major_digit"}) {
    auto r = rod_named(rods, name);
    r->a += dvec3(3, 5, 0), r->b += dvec3(3, 5, 0);
  }
  const auto ulna = rod_named(rods, "l_ulna");
  // 20 deg off the ulna's axis and 31 deg off the hand's (so that the alula's rule, within 25 deg of the hand, passes
  // it).
  const dvec3 along = glm::normalize(ulna->b - ulna->a);
  const dvec3 dir = std::cos(0.349) * along + std::sin(0.349) * dvec3(0, 1, 0);
  rods.push_back({"l_ulna (distal fragment)", ulna->b + 1.0 * dir, ulna->b + 21.0 * dir, 60});
  const BoneNaming n = name_rods(rods);
  const auto cmc = static_cast<std::size_t>(rod_named(rods, "l_carpometacarpus") - rods.begin());
  EXPECT_EQ(n.names[cmc], "l_carpometacarpus") << n.reasons[cmc];
  EXPECT_EQ(n.names.back(), "") << n.reasons.back();
  EXPECT_NE(n.reasons.back().find("beyond the forearm in line with it"), std::string::npos) << n.reasons.back();
}

// A piece beyond the hand longer than any major digit (a forearm bone the chain passed over) is not named the major
// digit: it says why, and the digit is missing with that reason.
TEST(BoneNaming, APieceBeyondTheHandTooLongForADigitIsNotTheMajorDigit) {
  auto rods = skeleton();
  auto digit = rod_named(rods, "l_major_digit");
  digit->b = digit->a + 60.0 * glm::normalize(digit->b - digit->a);  // 0.32 of the 190 mm body; a digit is 0.10
  digit->volume = 400.0;
  const BoneNaming n = name_rods(rods);
  const auto i = static_cast<std::size_t>(digit - rods.begin());
  EXPECT_EQ(n.names[i], "") << n.reasons[i];
  EXPECT_NE(n.reasons[i].find("more than one bone (a major_digit is at most 0.15)"), std::string::npos) << n.reasons[i];
  EXPECT_TRUE(std::any_of(n.missing.begin(), n.missing.end(),
                          [](const std::string& m) { return m.rfind("l_major_digit: piece beyond", 0) == 0; }));
  EXPECT_EQ(n.names[static_cast<std::size_t>(rod_named(rods, "r_major_digit") - rods.begin())], "r_major_digit");
}

// Found on the phantom family: a small piece of the bill 4 mm ahead of the skull, not touching it, was the most
// anterior sizeable midline piece and took the skull's name; the skull, held low, then took the sternum's. The
// largest midline piece within a tenth of the body of the tip is the skull; the tip, apart from it, is left unnamed.
TEST(BoneNaming, ABillPieceApartFromTheSkullDoesNotTakeItsName) {
  auto rods = skeleton();
  *rod_named(rods, "skull") = {"skull", {75, 0, -26}, {95, 0, -28}, 1800};
  rods.push_back({"bill tip", {100, 0, -28}, {108, 0, -29}, 110});
  const BoneNaming n = name_rods(rods);
  const auto i = static_cast<std::size_t>(rod_named(rods, "skull") - rods.begin());
  EXPECT_EQ(n.names[i], "skull") << n.reasons[i];
  EXPECT_EQ(n.reasons[i], "largest midline piece near the most anterior sizeable one");
  EXPECT_EQ(n.names[static_cast<std::size_t>(rod_named(rods, "sternum") - rods.begin())], "sternum");
  EXPECT_EQ(n.names.back(), "") << n.reasons.back();
  EXPECT_EQ(n.part_of.back(), "");
}

// A skull in two parts that touch (the bill's tip cut from the braincase), the head held low and forward so that the
// braincase lies below the sternum: the braincase, the largest part touching the most anterior piece, is the skull,
// and the sternum's rule (the most ventral large midline piece) no longer takes it.
TEST(BoneNaming, TheLargestPartOfASkullInPartsIsTheSkullThoughItLiesBelowTheSternum) {
  auto rods = skeleton();
  auto skull = rod_named(rods, "skull");
  *skull = {"skull", {75, 0, -26}, {99, 0, -28}, 1800};
  rods.push_back({"bill tip", {99, 0, -28}, {112, 0, -30}, 150});
  BoneNamingOptions o;
  o.touch_mm = 0.3;
  const BoneNaming n = name_rods(rods, {}, o);
  const auto i = static_cast<std::size_t>(rod_named(rods, "skull") - rods.begin());
  EXPECT_EQ(n.names[i], "skull") << n.reasons[i];
  EXPECT_NE(n.reasons[i].find("largest piece touching"), std::string::npos) << n.reasons[i];
  EXPECT_EQ(n.names[static_cast<std::size_t>(rod_named(rods, "sternum") - rods.begin())], "sternum");
  EXPECT_EQ(n.names.back(), "") << n.reasons.back();
  EXPECT_EQ(n.part_of.back(), "skull") << n.reasons.back();
}

// A fragment of the sternum beside it, lateral, anterior of its centre and pointing dorso-ventrally, is too short for
// a coracoid (a tenth of the body): the coracoid farther along is named, not the fragment.
TEST(BoneNaming, AShortFragmentAtTheSternumIsNotTheCoracoid) {
  auto rods = skeleton();
  // 10 mm (0.05 of the body), nearer to the sternum than the coracoid's foot is
  rods.push_back({"sternum fragment", {18, 10, -16}, {18.5, 10.2, -26}, 120});
  const BoneNaming n = name_rods(rods);
  const auto c = static_cast<std::size_t>(rod_named(rods, "l_coracoid") - rods.begin());
  EXPECT_EQ(n.names[c], "l_coracoid") << n.reasons[c];
  EXPECT_EQ(n.names.back(), "") << n.reasons.back();
}

// A forearm folded down past the sternum's front (56 mm, 0.29 of the body; a coracoid is at most 1.5 x 0.17), lateral
// and dorso-ventral, nearer to the sternum than the coracoid's foot: it is not the coracoid.
TEST(BoneNaming, APieceTooLongForACoracoidIsNotTheCoracoid) {
  auto rods = skeleton();
  rods.push_back({"folded forearm", {24, 9.6, -18}, {27, 11, 38}, 500});
  const BoneNaming n = name_rods(rods);
  const auto c = static_cast<std::size_t>(rod_named(rods, "l_coracoid") - rods.begin());
  EXPECT_EQ(n.names[c], "l_coracoid") << n.reasons[c];
  EXPECT_NE(n.names.back(), "l_coracoid");
}

// A thin braincase split from a thick bill at the thickness jump between them: the bill is the most anterior
// sizeable piece and names the skull; the braincase is left unnamed. Before, the furcula rule took it (the largest
// midline piece anterior of the sternum and ventral of the column, which a head held low is); the furcula is
// nearer to the sternum.
TEST(BoneNaming, ABraincaseSplitFromTheBillIsNotTakenForTheFurcula) {
  auto rods = skeleton();
  auto skull = rod_named(rods, "skull");
  // The head held low (below the column's level, as the sample phantom's body axes put its braincase).
  skull->a.z -= 65.0, skull->b.z -= 65.0;
  const dvec3 cut = glm::mix(skull->a, skull->b, 0.3);
  Rod braincase{"skull (braincase)", skull->a + 0.35 * (cut - skull->a), cut, 600};
  skull->a = cut;
  skull->volume = 1400;
  rods.push_back(braincase);
  const BoneNaming n = name_rods(rods);
  EXPECT_EQ(n.names.back(), "") << n.reasons.back();
  for (std::size_t i = 0; i + 1 < rods.size(); ++i)
    if (rods[i].name == "skull" || rods[i].name == "furcula" || rods[i].name.rfind("cervical_", 0) == 0) {
      EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
    }
}

// The same braincase, and the sternum's posterior half split from its anterior one, touching their bones (split
// parts of one connected piece, touch_mm): they are fragments of the skull and the sternum, merged into their labels
// by the separation. A small piece touching the skull (a vertebra the naming left unnamed) is not.
TEST(BoneNaming, LargeTouchingMidlinePiecesAreFragmentsOfTheSkullAndTheSternum) {
  auto rods = skeleton();
  auto find = [&](const std::string& name) { return rod_named(rods, name); };
  auto skull = find("skull");
  skull->a.z -= 65.0, skull->b.z -= 65.0;  // the head held low, as in the sample phantom's body axes
  const dvec3 cut = glm::mix(skull->a, skull->b, 0.3);
  const Rod braincase{"braincase", skull->a, cut, 600};
  const Rod bit{"bit", skull->b + dvec3(0, 0, 4), skull->b + dvec3(-4, 0, 6), 40};
  skull->a = cut + 0.5 * glm::normalize(skull->b - skull->a);
  skull->volume = 1400;
  auto sternum = find("sternum");
  const Rod back_half{"sternum (posterior half)", sternum->a, dvec3(-5, 0, -17), 1500};
  sternum->a = dvec3(-4, 0, -17);
  sternum->volume = 1500;
  rods.push_back(braincase);
  rods.push_back(back_half);
  rods.push_back(bit);
  BoneNamingOptions o;
  o.touch_mm = 2.0;
  const BoneNaming n = name_rods(rods, {}, o);
  const std::size_t first_added = rods.size() - 3;
  EXPECT_EQ(n.part_of[first_added], "skull") << n.reasons[first_added];
  EXPECT_EQ(n.part_of[first_added + 1], "sternum") << n.reasons[first_added + 1];
  EXPECT_NE(n.reasons[first_added + 1].find("fragment of sternum"), std::string::npos) << n.reasons[first_added + 1];
  EXPECT_EQ(n.part_of[first_added + 2], "") << n.reasons[first_added + 2];  // 3 % of the skull
  for (std::size_t i = 0; i < first_added; ++i) {
    // The axial bones keep their names (the rods of the wings touch at this touch_mm: forearm fragments).
    if (rods[i].name.rfind("l_", 0) == 0 || rods[i].name.rfind("r_", 0) == 0) continue;
    EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
    EXPECT_EQ(n.part_of[i], "") << rods[i].name;
  }
}

// A femur in fragments (its thin cortex around the marrow falls apart at 1 mm voxels): the leg is anchored on the
// tibiotarsus, the longest leg bone, so it and the tarsometatarsus and toes beyond it are still found; the femur is
// the larger fragment at the hip. Before, the chain took the fragment nearest the hip and found nothing beyond it.
TEST(BoneNaming, AFemurInFragmentsStillGivesTheLegBeyondIt) {
  auto rods = skeleton();
  for (auto& r : rods)
    if (r.name.size() > 2 && r.name.substr(2) == "femur") {
      const dvec3 a = r.a, b = r.b;
      r.b = glm::mix(a, b, 0.35), r.volume = 120;  // the head and neck, 8 mm
      rods.push_back({r.name.substr(0, 2) + "femur fragment", glm::mix(a, b, 0.55), glm::mix(a, b, 0.7), 40});
    }
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i) {
    if (rods[i].name.find("fragment") != std::string::npos) {
      EXPECT_EQ(n.names[i], "") << rods[i].name << ": " << n.reasons[i];
    } else {
      EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
    }
  }
}

// Found on the phantom family: with the tibiotarsus in fragments, the whole tarsometatarsus was the longest
// piece below the body and was named tibiotarsus, and a toe then the tarsometatarsus. A piece shorter than half a
// tibiotarsus's proportion of the body is not one: the leg is reported missing from there instead.
TEST(BoneNaming, AWholeTarsometatarsusIsNotTakenForAFragmentedTibiotarsus) {
  auto rods = skeleton();
  for (auto& r : rods) {
    if (r.name == "l_tibiotarsus") {
      const dvec3 a = r.a, b = r.b;
      r.b = glm::mix(a, b, 0.4), r.volume = 150;  // 23 mm of 56
      rods.push_back({"l_tibiotarsus fragment", glm::mix(a, b, 0.5), glm::mix(a, b, 0.9), 150});
    }
    if (r.name == "l_tarsometatarsus") r.a = glm::mix(r.a, r.b, 0.1);  // 25 mm, 0.13 of the body
  }
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i) {
    if (rods[i].name == "l_tarsometatarsus" || rods[i].name.rfind("l_tibiotarsus", 0) == 0 ||
        rods[i].name.rfind("l_toe", 0) == 0) {
      EXPECT_NE(n.names[i], "l_tibiotarsus") << rods[i].name << ": " << n.reasons[i];
    }
    if (rods[i].name.rfind("l_toe", 0) == 0) {
      EXPECT_NE(n.names[i], "l_tarsometatarsus") << rods[i].name;
    }
  }
  EXPECT_TRUE(std::any_of(n.missing.begin(), n.missing.end(), [](const std::string& m) {
    return m.rfind("l_tibiotarsus: ", 0) == 0;
  })) << ::testing::PrintToString(n.missing);
}

// A piece nearer the wrist than the hand but far too long for one (0.34 of the body; at most 1.5 x 0.19): on the
// phantom family such a piece held an ulna's distal half or a merge of fragments; it was taken for the hand, refused as
// more than one bone, and the wrist reported missing. It is passed over and the hand found beyond it.
TEST(BoneNaming, APieceTooLongForAHandIsPassedOverAtTheWrist) {
  auto rods = skeleton();
  // Touching the ulna's end as the hand does; first in the list, so that it comes first at the same gap.
  rods.insert(rods.begin(), {"l_forearm part", {31, 39.6, 4}, {-30, 60, 4}, 300});
  const BoneNaming n = name_rods(rods);
  const auto at = [&](const std::string& piece) {
    return static_cast<std::size_t>(rod_named(rods, piece) - rods.begin());
  };
  EXPECT_EQ(n.names[at("l_carpometacarpus")], "l_carpometacarpus") << ::testing::PrintToString(n.missing);
  EXPECT_EQ(n.names[at("l_forearm part")], "");
  EXPECT_NE(n.reasons[at("l_forearm part")].find("too long for a hand"), std::string::npos)
      << n.reasons[at("l_forearm part")];
  EXPECT_EQ(n.names[at("r_carpometacarpus")], "r_carpometacarpus");
}

// Found on the phantom family: the tarsometatarsus merged into the tibiotarsus's piece and toes 2-4 left one
// piece beyond it, a fan as broad as it is long. That piece is the longest beyond the tibiotarsus, and was named
// the tarsometatarsus (4 of the family's wrong names); a rod of the same length there still is.
TEST(BoneNaming, AFanOfToesBeyondTheTibiotarsusIsNotTheTarsometatarsus) {
  auto rods = skeleton();
  rods.erase(std::remove_if(rods.begin(), rods.end(),
                            [](const Rod& r) {
                              return r.name == "l_tarsometatarsus" || r.name == "l_toe_2" || r.name == "l_toe_3" ||
                                     r.name == "l_toe_4";
                            }),
             rods.end());
  rod_named(rods, "l_tibiotarsus")->b = {-34, 22, -102};  // 73 mm: tibiotarsus and tarsometatarsus in one piece
  rods.push_back({"l_toes", {-31, 22, -104}, {-10, 22, -106}, 97, 15.0});
  const auto named_as = [&](const BoneNaming& n, const std::string& piece) {
    return n.names[static_cast<std::size_t>(rod_named(rods, piece) - rods.begin())];
  };
  const BoneNaming fan = name_rods(rods);
  EXPECT_EQ(named_as(fan, "l_tibiotarsus"), "l_tibiotarsus");
  EXPECT_EQ(named_as(fan, "l_toes"), "");
  EXPECT_TRUE(std::any_of(fan.missing.begin(), fan.missing.end(), [](const std::string& m) {
    return m.rfind("l_tarsometatarsus: ", 0) == 0 && m.find("a fan, not a rod") != std::string::npos;
  })) << ::testing::PrintToString(fan.missing);
  EXPECT_EQ(named_as(fan, "r_tarsometatarsus"), "r_tarsometatarsus");

  rod_named(rods, "l_toes")->breadth = 4.0;  // the same piece as a rod
  EXPECT_EQ(named_as(name_rods(rods), "l_toes"), "l_tarsometatarsus");
}

// The hand in two pieces: its major and minor metacarpals side by side, the thin minor one nearer the forearm. The
// larger is the carpometacarpus (the minor one alone would tilt and shift the hand's axis); the minor is left out
// with its reason.
TEST(BoneNaming, AHandInTwoMetacarpalPiecesIsNamedByTheMajorOne) {
  auto rods = skeleton();
  auto hand = rod_named(rods, "l_carpometacarpus");
  hand->volume = 160;
  const dvec3 toward_forearm(0.0, -2.5, 0.0);
  Rod minor{"l_carpometacarpus (minor metacarpal)", hand->a + toward_forearm + dvec3(-6, 0, 0),
            hand->b + toward_forearm + dvec3(6, 0, 0), 30};
  rods.push_back(minor);
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i + 1 < rods.size(); ++i) EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
  EXPECT_EQ(n.names.back(), "");
  EXPECT_NE(n.reasons.back().find("metacarpal piece beside l_carpometacarpus"), std::string::npos) << n.reasons.back();
}

// A raised head tilts the body's long axis (the mask's, 35 deg on the sample phantom) against the vertebral column; the
// scapula blade lies along the column. Here the shoulder girdle and spine are tilted 40 deg within the body frame: the
// scapulae are 47 deg off its long axis, 12 off the column, and are found.
TEST(BoneNaming, TheScapulaLiesAlongTheVertebralColumnNotTheBodyAxis) {
  auto rods = skeleton();
  const double c = std::cos(-40.0 * 3.14159265358979323846 / 180.0),
               sn = std::sin(-40.0 * 3.14159265358979323846 / 180.0);
  const dvec3 pivot(0.0, 0.0, 14.0);
  auto tilt = [&](dvec3 p) {
    p -= pivot;
    return pivot + dvec3(c * p.x - sn * p.z, p.y, sn * p.x + c * p.z);
  };
  for (auto& r : rods)
    if (r.name == "thoracic_spine" || r.name.find("scapula") != std::string::npos) r.a = tilt(r.a), r.b = tilt(r.b);
  const BoneNaming n = name_rods(rods);
  for (std::size_t i = 0; i < rods.size(); ++i)
    if (rods[i].name.find("scapula") != std::string::npos || rods[i].name == "thoracic_spine") {
      EXPECT_EQ(n.names[i], rods[i].name) << n.reasons[i];
    }
}

}  // namespace
}  // namespace ivorybill::rig
