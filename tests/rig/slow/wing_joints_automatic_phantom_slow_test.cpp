// Automatic bone separation (no landmarks) and geometric wing joint centres on the sample phantom, measured
// against the truth (joint centres, bone label map): the thin-cortex mask at 250 HU alone (no cavities or holes
// filled, no splits at thickness jumps), and the rig pipeline's configuration (pipelines/rig.yaml: pneumatic
// cavities filled, enclosed holes filled, splits at thickness jumps). Prints per joint the error (mm, voxels), sd,
// error/sd and fit time; asserts the state reached with tolerances. Slow: a phantom per case.
#include <algorithm>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "rig/bone_separation.h"
#include "rig/joint_centres.h"
#include "rig/pneumatic_cavities.h"
#include "volume/connected_components.h"
#include "volume/thin_cortex_bone_mask.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::rig {
namespace {

constexpr double kVoxelMm = 1.217197;  // sample: mean of the voxel diagonal's components (1.04, 1.04, 1.667)

struct JointMeasure {
  CentreEstimate estimate;
  double error_mm = -1.0;
  double fit_ms = 0.0;
};

struct Measured {
  BoneSeparationResult separation;
  std::map<std::string, JointMeasure> joints;
  // Per named bone: truth voxels of each truth bone inside it; per truth bone: its total truth voxels.
  std::map<std::string, std::map<std::string, long>> content;
  std::map<std::string, long> truth_total;
  double fill_mm3 = 0.0;
};

Measured run(phantom::Pose pose, bool pipeline) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  po.pose = pose;
  const phantom::Phantom ph = phantom::make_phantom(po);
  volume::ThinCortexOptions tc;
  tc.core_hu = volume::suggest_thresholds(ph.ct).tissue_bone_hu;
  tc.low_hu = 250;  // pipelines/rig.yaml bone_mask.thin_cortex_low_hu
  LabelMap mask = volume::thin_cortex_bone_mask(ph.ct, tc).mask;
  // The bone the rig stage separates: the bone mask without the faint voxels beside core bone, its specks dropped.
  volume::drop_faint_beside_core(ph.ct, tc.core_hu, volume::CoreHalo::any_core, mask);
  volume::remove_small_components(mask, 5.0);  // bone_mask.min_island_mm3
  Measured r;
  BoneSeparationOptions so;  // the defaults: holes filled, splits at thickness jumps (the rig stage's)
  if (pipeline) {
    const PneumaticCavityResult filled = fill_pneumatic_cavities(ph.ct, mask);
    r.fill_mm3 = filled.added_mm3;
    mask = filled.mask;
  } else {
    // The mask alone: no hole filling, no jump splits, the deeper split depth.
    so.thickness_jump_ratio = 0.0;
    so.min_split_depth_voxels = 0.9;
    so.max_hole_mm3 = 0.0;
  }
  r.separation = separate_bones(mask, Plane{{1, 0, 0}, {0, 0, 0}}, {}, so);  // the phantom's midsagittal plane
  std::map<int, std::string> truth_name;
  for (const auto& b : ph.truth["bones"]) truth_name[b["id"].get<int>()] = b["name"].get<std::string>();
  for (std::size_t v = 0; v < ph.bones.voxels.size(); ++v) {
    if (!ph.bones.voxels[v]) continue;
    const std::string& t = truth_name[ph.bones.voxels[v]];
    ++r.truth_total[t];
    if (const int l = r.separation.labels.voxels[v]; l > 0) {
      const std::string& n = r.separation.bones[static_cast<std::size_t>(l - 1)].name;
      if (!n.empty()) ++r.content[n][t];
    }
  }
  std::map<std::string, glm::dvec3> truth;
  for (const auto& j : ph.truth["joints"]) {
    const auto c = j["centre_mm"];
    truth[j["name"].get<std::string>()] = {c[0].get<double>(), c[1].get<double>(), c[2].get<double>()};
  }
  for (const JointCentreDetail& d : geometric_joint_centre_details(r.separation)) {
    JointMeasure m;
    m.estimate = d.estimate;
    m.error_mm = glm::length(d.estimate.centre - truth.at(d.spec.joint));
    if (!d.fit_report.is_null()) m.fit_ms = d.fit_report.value("solve_ms", 0.0);
    const double sd = d.estimate.sd_mm();
    if (d.estimate.identifiable)
      std::printf("%s %s %-10s %-9s error %6.2f mm = %5.2f voxels, sd %5.2f mm, error/sd %6.2f, fit %5.2f ms\n",
                  phantom::to_string(pose).c_str(), pipeline ? "pipeline  " : "mask alone", d.spec.joint.c_str(),
                  d.fit.c_str(), m.error_mm, m.error_mm / kVoxelMm, sd, m.error_mm / sd, m.fit_ms);
    else
      std::printf("%s %s %-10s unidentifiable: %s\n", phantom::to_string(pose).c_str(),
                  pipeline ? "pipeline  " : "mask alone", d.spec.joint.c_str(), d.estimate.reason.c_str());
    r.joints[d.spec.joint] = m;
  }
  for (const std::string s : {"l_", "r_"}) {
    const auto& sh = r.joints[s + "shoulder"].estimate;
    const auto& el = r.joints[s + "elbow"].estimate;
    if (sh.identifiable && el.identifiable)
      std::printf("%s humerus length %.2f mm (truth 66.00)\n", s.c_str(), glm::length(sh.centre - el.centre));
  }
  std::printf("%s %s: %d pieces, %d after splitting, %d named, cavities %.0f mm3, holes %.0f mm3, %.2f s\n",
              phantom::to_string(pose).c_str(), pipeline ? "pipeline" : "mask alone", r.separation.connected_pieces,
              r.separation.split_pieces, r.separation.named_count(), r.fill_mm3, r.separation.filled_holes_mm3,
              r.separation.seconds);
  return r;
}

// Fraction of truth bone `t`'s voxels that lie in the piece named `n`.
double share(const Measured& r, const std::string& n, const std::string& t) {
  const auto it = r.content.find(n);
  if (it == r.content.end() || !it->second.count(t)) return 0.0;
  return static_cast<double>(it->second.at(t)) / static_cast<double>(r.truth_total.at(t));
}

// Measured 2026-12-15 (shoulders 2026-12-23). The mask alone, tucked: 55 pieces, the pneumatic humerus is ~13 % in the
// mask (157 of 1243 truth voxels) and falls apart; the shoulders come from the sphere fallback on a 10-16 mm3
// fragment of the head: l 3.20 mm (sd 1.84, error/sd 1.74), r 2.76 mm (sd 0.69, error/sd 4.0; the ball patch at
// the pipeline's 6 mm contact); elbows and wrists unidentifiable (one piece holds the distal humerus, radius and ulna).
// Spread: every wing joint unidentifiable (a scapula must be a tenth of the body long: a femur fragment would otherwise
// be named scapula and put the left shoulder 64.6 mm off as "identifiable").
TEST(WingJointsAutomatic, MaskAlone) {
  const Measured t = run(phantom::Pose::tucked, false);
  for (const std::string s : {"l_", "r_"}) {
    const JointMeasure& m = t.joints.at(s + "shoulder");
    ASSERT_TRUE(m.estimate.identifiable) << s << "shoulder: " << m.estimate.reason;
    EXPECT_LT(m.error_mm, 3.5) << s << "shoulder";
    EXPECT_LT(m.error_mm / m.estimate.sd_mm(), 6.0) << s << "shoulder";
    EXPECT_LT(m.fit_ms, 50.0);
    for (const std::string j : {"elbow", "wrist"}) {
      EXPECT_FALSE(t.joints.at(s + j).estimate.identifiable) << s << j;
      EXPECT_FALSE(t.joints.at(s + j).estimate.reason.empty()) << s << j;
    }
    EXPECT_LT(share(t, s + "humerus", s + "humerus"), 0.05);  // a fragment
  }
  const Measured sp = run(phantom::Pose::spread, false);
  for (const auto& [name, m] : sp.joints) {
    if (!m.estimate.identifiable) {
      EXPECT_FALSE(m.estimate.reason.empty()) << name;
    } else {
      EXPECT_LT(m.error_mm, 5.0) << name;  // no confident answer on a misnamed bone
    }
  }
}

// Measured 2026-12-23. Pipeline configuration, tucked: the humeri hold 98-100 % of their truth voxels
// and under 15 % of the forearm's; the left radius and ulna are separate pieces (their distal ends, merged at
// the wrist, form a third piece, joined to the ulna as its fragment). Error / sd / error÷sd:
// l shoulder 1.00 / 0.52 / 1.94 (ellipsoid), r shoulder 1.12 / 0.59 / 1.90 (sphere), l elbow 1.03 / 0.51 /
// 2.02, r elbow 1.04 / 0.55 / 1.91 (end-cap sphere); humerus lengths (shoulder to elbow) 65.56 / 65.34 mm
// (truth 66.00, -0.7 / -1.0 %); wrists l 2.24 / 1.15 / 1.95, r 2.00 / 1.38 / 1.45 (crossing of the
// carpometacarpus's and the forearm's long axes: the hand's proximal end is not complete in the mask for an
// end-cap sphere; joining the forearm's distal fragments to the radius and ulna keeps the chain from taking
// them for the carpometacarpus). Spread: r shoulder 3.36 mm; the elbows unidentifiable (each humerus's distal
// end went to the forearm's piece); l shoulder 7.11 mm with an sd of 0.57 (the left coracoid merges with the
// furcula, and the head's patch takes part of it: a confident miss this test does not hide).
TEST(WingJointsAutomatic, PipelineConfiguration) {
  const Measured t = run(phantom::Pose::tucked, true);
  for (const std::string s : {"l_", "r_"}) {
    EXPECT_GT(share(t, s + "humerus", s + "humerus"), 0.95) << s;
    EXPECT_LT(share(t, s + "humerus", s + "radius") + share(t, s + "humerus", s + "ulna"), 0.5) << s;
    const JointMeasure& m = t.joints.at(s + "shoulder");
    ASSERT_TRUE(m.estimate.identifiable) << s << "shoulder: " << m.estimate.reason;
    EXPECT_LT(m.error_mm, 2.0) << s << "shoulder";
    EXPECT_LT(m.fit_ms, 50.0);
    const JointMeasure& e = t.joints.at(s + "elbow");
    ASSERT_TRUE(e.estimate.identifiable) << s << "elbow: " << e.estimate.reason;
    EXPECT_LT(e.error_mm, kVoxelMm) << s << "elbow";
    EXPECT_LT(e.fit_ms, 50.0);
    for (const JointMeasure* j : {&m, &e}) {
      EXPECT_GT(j->error_mm / j->estimate.sd_mm(), 0.3) << s;
      EXPECT_LT(j->error_mm / j->estimate.sd_mm(), 3.5) << s;
    }
    const double humerus = glm::length(m.estimate.centre - e.estimate.centre);
    EXPECT_NEAR(humerus, 66.0, 0.02 * 66.0) << s << "humerus length";  // truth: |shoulder - elbow| = 66 mm
  }
  for (const std::string s : {"l_", "r_"}) {
    const JointMeasure& w = t.joints.at(s + "wrist");
    ASSERT_TRUE(w.estimate.identifiable) << s << "wrist: " << w.estimate.reason;
    EXPECT_LT(w.error_mm, 3.0) << s << "wrist";
    EXPECT_LT(w.error_mm / w.estimate.sd_mm(), 3.0) << s << "wrist";
    EXPECT_GT(w.error_mm / w.estimate.sd_mm(), 0.3) << s << "wrist";
    // Radius length (elbow to wrist, truth 70 mm): measured 68.1 / 68.3 mm, -2.7 / -2.4 %.
    const double radius = glm::length(t.joints.at(s + "elbow").estimate.centre - w.estimate.centre);
    EXPECT_NEAR(radius, 70.0, 0.04 * 70.0) << s << "radius length";
  }
  EXPECT_GT(share(t, "l_carpometacarpus", "l_carpometacarpus"), 0.3);  // 72 of 201: half is not in the mask
  EXPECT_GT(share(t, "l_radius", "l_radius"), 0.25);
  EXPECT_GT(share(t, "l_ulna", "l_ulna"), 0.4);
  const Measured sp = run(phantom::Pose::spread, true);
  const JointMeasure& rs = sp.joints.at("r_shoulder");
  ASSERT_TRUE(rs.estimate.identifiable) << rs.estimate.reason;
  EXPECT_LT(rs.error_mm, 3.5);
}

}  // namespace
}  // namespace ivorybill::rig
