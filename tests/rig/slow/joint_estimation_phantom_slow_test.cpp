// estimate_joints on the sample phantom (1.04 x 1.04 x 1.667 mm voxels; 1 voxel = 1.22 mm as the distance
// metrics count it) with the spread pose as second scan, on the true bone labels of both poses named by
// landmarks: the fits alone, with the bone mask and the naming out of the way. The functional lines and
// combined centres against the truth, and the sd against the error. Slow (two sample phantoms).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include <gtest/gtest.h>

#include "phantom/bone_landmarks.h"
#include "phantom/phantom.h"
#include "phantom/true_bone_mask.h"
#include "rig/joint_estimation.h"
#include "rig/joint_truth_errors.h"

namespace ivorybill::rig {
namespace {

TEST(JointEstimationSlow, SampleTwoPosesOnTrueBones) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  const phantom::Phantom tucked = phantom::make_phantom(po);
  po.pose = phantom::Pose::spread;
  const phantom::Phantom spread = phantom::make_phantom(po);
  // Landmarks inside each bone's cortex (the voxel above the thin-cortex level nearest the bone's centroid).
  std::vector<BoneSeed> seeds;
  for (const auto& [name, p] : phantom::bone_landmarks(tucked, 250.0)) seeds.push_back({name, p});
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  const BoneSeparationResult sep = separate_bones(phantom::true_bone_mask(tucked), std::nullopt, seeds);
  const LabelMap second = phantom::true_bone_mask(spread);
  const JointEstimation e = estimate_joints(sep, &second);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu_seconds = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  const glm::dvec3 s = tucked.bones.geometry.spacing;
  const nlohmann::json truth =
      joint_errors_against_truth(e, truth_joint_centres(tucked.truth), std::cbrt(s.x * s.y * s.z));
  const auto& t = truth["joints"];
  std::printf("sample, true bones, tucked -> spread (separation and estimation %.2f s):\n", seconds);
  for (const std::string name : {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"})
    std::printf("  %-10s %s\n", name.c_str(), t[name].dump().c_str());
  // Measured 2026-12-23: functional lines 0.04-1.64 mm from the true centres (shoulders 0.04 / 0.05, elbows
  // 0.51 / 0.31, wrists 1.64 / 1.50); combined shoulders 0.96 / 1.02, elbows 0.80 / 0.79, wrists 1.71 / 1.58 mm
  // (geometric: the crossing of the long axes), err/sd 1.3-2.9.
  for (const std::string name : {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"})
    EXPECT_LT(t[name]["functional"]["line_distance_voxels"].get<double>(), 1.5) << name << t[name].dump(1);
  for (const std::string name : {"l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"}) {
    ASSERT_TRUE(t[name].contains("combined")) << name << t[name].dump(1);
    // Target 1 voxel: met by the shoulders and elbows within 1.25; the wrists, whose carpal bones are below the
    // voxel, within 2.5.
    EXPECT_LT(t[name]["combined"]["error_voxels"].get<double>(), name.find("wrist") != std::string::npos ? 2.5 : 1.25)
        << name;
    const double ratio = t[name]["combined"]["error_over_sd"].get<double>();
    EXPECT_GT(ratio, 0.3) << name;
    EXPECT_LT(ratio, 3.0) << name;
  }
  // The rig stage's time target is 10 s in all; the estimation is most of it. On a shared, loaded machine the wall
  // time counts other processes' work too, and the process's CPU time counts every thread's: the smaller of the
  // two bounds the work either way.
  std::printf("wall %.2f s, process CPU %.2f s\n", seconds, cpu_seconds);
  EXPECT_LT(std::min(seconds, cpu_seconds), 10.0);
}

}  // namespace
}  // namespace ivorybill::rig
