// Geometric joint centres on the phantom (tiny and sample presets), bones separated with one landmark per
// bone (the mask voxel nearest its truth centroid, as the bone separation slow test places them), measured
// against the truth's joint centres: error and sd per joint. Slow (a phantom per case).
#include <cstdio>
#include <cstdlib>
#include <map>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "rig/bone_separation.h"
#include "rig/joint_centres.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/thin_cortex_bone_mask.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::rig {
namespace {

struct Measured {
  CentreEstimate estimate;
  double error_mm = -1.0;  // distance to the truth's centre; -1 when the truth has no such joint
  std::size_t patch_points = 0;
  std::string fit;
};

// thin: the thin-cortex (hysteresis) bone mask instead of the half-maximum threshold.
std::map<std::string, Measured> run(phantom::Preset preset, phantom::Pose pose, bool thin) {
  phantom::PhantomOptions o;
  o.preset = preset;
  o.pose = pose;
  const phantom::Phantom ph = phantom::make_phantom(o);
  const double core_hu = volume::suggest_thresholds(ph.ct).tissue_bone_hu;
  volume::ThinCortexOptions tc;
  tc.core_hu = core_hu;
  LabelMap m = thin ? volume::thin_cortex_bone_mask(ph.ct, tc).mask : volume::threshold_mask(ph.ct, core_hu);
  volume::remove_small_components(m, 5.0);
  const volume::IndexBox box = *volume::nonzero_bounds(m, 2);
  const LabelMap mask = volume::crop(m, box), truth = volume::crop(ph.bones, box);
  const auto& g = mask.geometry;
  auto point = [&](std::size_t v) {
    const auto n = static_cast<std::int64_t>(v);
    return g.index_to_physical(glm::dvec3(n % g.dims[0], (n / g.dims[0]) % g.dims[1], n / (g.dims[0] * g.dims[1])));
  };
  // One landmark per bone: the bone's mask voxel nearest to the centroid of its truth voxels (two passes
  // over the volume, so that the medium preset stays affordable).
  std::map<int, std::pair<glm::dvec3, std::int64_t>> sum;
  for (std::size_t v = 0; v < truth.voxels.size(); ++v)
    if (truth.voxels[v]) {
      auto& [c, n] = sum[truth.voxels[v]];
      c += point(v), ++n;
    }
  std::map<int, std::pair<double, glm::dvec3>> nearest;
  for (auto& [id, cn] : sum) {
    cn.first /= static_cast<double>(cn.second);
    nearest[id] = {1e300, cn.first};
  }
  for (std::size_t v = 0; v < truth.voxels.size(); ++v)
    if (truth.voxels[v] && mask.voxels[v]) {
      auto& [best, at] = nearest[truth.voxels[v]];
      const glm::dvec3 p = point(v);
      const double dist = glm::length(p - sum[truth.voxels[v]].first);
      if (dist < best) best = dist, at = p;
    }
  std::vector<BoneSeed> seeds;
  for (const auto& b : ph.truth["bones"])
    if (const auto it = nearest.find(b["id"].get<int>()); it != nearest.end())
      seeds.push_back({b["name"].get<std::string>(), it->second.second});
  const BoneSeparationResult sep = separate_bones(mask, Plane{{1, 0, 0}, {0, 0, 0}}, seeds);
  std::map<std::string, glm::dvec3> truth_centre;
  for (const auto& j : ph.truth["joints"]) {
    const auto c = j["centre_mm"];
    truth_centre[j["name"].get<std::string>()] = {c[0].get<double>(), c[1].get<double>(), c[2].get<double>()};
  }
  std::map<std::string, Measured> out;
  for (const JointCentreDetail& d : geometric_joint_centre_details(sep)) {
    Measured r;
    r.estimate = d.estimate;
    r.patch_points = d.patch.points.size();
    r.fit = d.fit;
    if (const auto it = truth_centre.find(d.spec.joint); it != truth_centre.end())
      r.error_mm = glm::length(d.estimate.centre - it->second);
    std::printf("%s %s %s %-11s %-9s points %5zu  %s  error %7.2f mm  sd %9.2f mm  %s\n",
                phantom::to_string(preset).c_str(), phantom::to_string(pose).c_str(), thin ? "thin" : "half",
                d.spec.joint.c_str(), d.fit.c_str(), r.patch_points,
                d.estimate.identifiable ? "identifiable  " : "unidentifiable", r.error_mm, d.estimate.sd_mm(),
                d.estimate.reason.c_str());
    if (!d.patch.points.empty() && truth_centre.count(d.spec.joint)) {
      glm::dvec3 mean(0.0);
      for (const auto& p : d.patch.points) mean += p;
      mean /= static_cast<double>(d.patch.points.size());
      std::printf("    patch centroid %.2f mm and bone-end location %.2f mm from the truth centre\n",
                  glm::length(mean - truth_centre[d.spec.joint]),
                  glm::length(d.patch.joint_location - truth_centre[d.spec.joint]));
    }
    if (!d.fit_report.is_null() && d.fit_report.contains("radius_mm"))
      std::printf("    radius %.2f mm, rms %.2f mm, cap %.0f deg, coverage %.2f, axis %s\n",
                  d.fit_report["radius_mm"].get<double>(), d.fit_report["rms_residual_mm"].get<double>(),
                  d.fit_report.value("cap_half_angle_deg", 0.0), d.fit_report.value("end_cap_coverage", 0.0),
                  d.fit_report.value("axis", nlohmann::json()).dump().c_str());
    out[d.spec.joint] = r;
  }
  return out;
}

// Measured 2026-12 (commit of this file). Half-maximum mask: the pneumatic humerus (0.6 mm cortex) is not
// in the mask at tiny or sample, so every shoulder and elbow is unidentifiable with "l_humerus not found in
// the bone mask"; the wrists are too (forearm absent, or 6 contact points). Thin-cortex mask, sample: 5
// of 12 joints identifiable (r_shoulder sphere 6.8 mm off, sd 0.2; elbows 6.5 and 14.6 mm, sd 1.7-1.9;
// r_wrist 7.8 mm, sd 4.2): the patches lie 7-15 mm from the true centres (the contact found is between
// shafts, the heads and condyles being mostly outside the 1 mm mask), so the sds understate the errors.
// The bounds below hold that state: missing bones are reported, and a centre that is reported lies
// within 20 mm of the joint (the patch is near the right bone end).
// 2026-12-15 (hinge_axes_fallback, hinge_end_cap_fraction): with the thin-cortex mask and landmarks the wrists
// come from the crossing of the forearm's and the carpometacarpus's long axes: sample tucked 2.10 / 2.07 mm
// (sd 0.98 / 0.95), spread 2.45 / 2.78 mm (sd 0.66 / 0.79); the elbows (the humerus's end cap incomplete in
// this mask) from the crossing too, tucked 1.43 / 1.93 mm (sd 1.06 / 0.59), spread l 3.74 mm, r 14.6 mm
// (contact cylinder). The bounds below still hold.
TEST(JointCentresPhantom, TinyAndSample) {
  for (auto [preset, pose] : {std::pair{phantom::Preset::tiny, phantom::Pose::tucked},
                              {phantom::Preset::sample, phantom::Pose::tucked},
                              {phantom::Preset::sample, phantom::Pose::spread}}) {
    for (bool thin : {false, true}) {
      const auto r = run(preset, pose, thin);
      ASSERT_EQ(r.size(), 6u);
      for (const auto& [joint, m] : r) {
        ASSERT_GE(m.error_mm, 0.0) << joint << " not in the truth";
        if (m.estimate.identifiable) {
          EXPECT_LT(m.error_mm, 20.0) << joint;
          EXPECT_LT(m.estimate.sd_mm(), 5.0) << joint;
        } else {
          EXPECT_FALSE(m.estimate.reason.empty()) << joint;
          EXPECT_GE(m.estimate.sd_mm(), 1e3) << joint;
        }
      }
      if (!thin)
        for (const std::string s : {"l_", "r_"})
          for (const std::string j : {"shoulder", "elbow"}) {
            const CentreEstimate& e = r.at(s + j).estimate;
            EXPECT_FALSE(e.identifiable);
            EXPECT_EQ(e.reason, s + "humerus not found in the bone mask");
          }
    }
  }
}

// The medium preset (0.52 mm voxels), where the humerus is in the mask: run only on request
// (IVORYBILL_RIG_MEDIUM=1; ~7 s per mask). Measured 2026-12, tucked, both masks alike: shoulders by the
// sphere fallback 3.15 / 4.87 mm off (sd 0.10 / 0.06 mm, radius 4.1 / 3.7 mm; the ellipsoid was not
// identifiable); elbows 8.96 / 8.82 mm off (sd 1.6 mm; radius 4.2-4.6 mm: the cylinder settles on the shaft
// next to the 2.6 mm condyles); wrists unidentifiable (axis point sd 6e3 mm; arc 35 deg).
TEST(JointCentresPhantom, MediumOnRequest) {
  if (!std::getenv("IVORYBILL_RIG_MEDIUM")) GTEST_SKIP() << "set IVORYBILL_RIG_MEDIUM=1 to run";
  for (bool thin : {false, true}) {
    const auto r = run(phantom::Preset::medium, phantom::Pose::tucked, thin);
    for (const std::string s : {"l_", "r_"}) {
      const Measured& m = r.at(s + "shoulder");
      ASSERT_TRUE(m.estimate.identifiable) << m.estimate.reason;
      EXPECT_LT(m.error_mm, 6.0) << s << "shoulder";
      const Measured& e = r.at(s + "elbow");
      if (e.estimate.identifiable) {
        EXPECT_LT(e.error_mm, 12.0) << s << "elbow";
      }
    }
  }
}

}  // namespace
}  // namespace ivorybill::rig
