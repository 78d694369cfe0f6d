// Bone separation on the phantom (tiny and sample presets, both poses), measured against the truth's bone
// label map: Dice per bone within the bone mask and the number of pieces named right. Slow (a phantom per
// case); needs ivorybill_phantom and ivorybill_volume in the link (tests/rig/CMakeLists.txt).
#include <map>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "rig/bone_separation.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::rig {
namespace {

struct Score {
  int named = 0, correct = 0, bones_in_mask = 0, dice_08 = 0;
  double mean_dice = 0;
};

// Bone mask as the bone_mask stage makes it (half-maximum threshold, specks < 5 mm3 dropped, cropped).
Score run(phantom::Preset preset, phantom::Pose pose, bool landmarks) {
  phantom::PhantomOptions o;
  o.preset = preset;
  o.pose = pose;
  const phantom::Phantom ph = phantom::make_phantom(o);
  LabelMap m = volume::threshold_mask(ph.ct, volume::suggest_thresholds(ph.ct).tissue_bone_hu);
  volume::remove_small_components(m, 5.0);
  const volume::IndexBox box = *volume::nonzero_bounds(m, 2);
  const LabelMap mask = volume::crop(m, box), truth = volume::crop(ph.bones, box);
  std::map<int, std::string> name_of;
  for (const auto& b : ph.truth["bones"]) name_of[b["id"].get<int>()] = b["name"].get<std::string>();
  // One landmark per bone: the bone's mask voxel nearest to the centroid of its truth voxels (a user clicks
  // inside the bone).
  std::vector<BoneSeed> seeds;
  const auto& g = mask.geometry;
  auto point = [&](std::size_t v) {
    const auto n = static_cast<std::int64_t>(v);
    return g.index_to_physical(glm::dvec3(n % g.dims[0], (n / g.dims[0]) % g.dims[1], n / (g.dims[0] * g.dims[1])));
  };
  if (landmarks)
    for (const auto& [id, name] : name_of) {
      glm::dvec3 c(0.0);
      std::int64_t n = 0;
      for (std::size_t v = 0; v < truth.voxels.size(); ++v)
        if (truth.voxels[v] == id) c += point(v), ++n;
      if (n == 0) continue;
      c /= static_cast<double>(n);
      double best = 1e300;
      glm::dvec3 at = c;
      for (std::size_t v = 0; v < truth.voxels.size(); ++v)
        if (truth.voxels[v] == id && mask.voxels[v] && glm::length(point(v) - c) < best)
          best = glm::length(point(v) - c), at = point(v);
      seeds.push_back({name, at});
    }
  const BoneSeparationResult r = separate_bones(mask, Plane{{1, 0, 0}, {0, 0, 0}}, seeds);
  Score s;
  std::vector<std::map<int, std::int64_t>> hist(r.bones.size() + 1);
  for (std::size_t v = 0; v < mask.voxels.size(); ++v)
    if (r.labels.voxels[v]) ++hist[r.labels.voxels[v]][truth.voxels[v]];
  for (const auto& b : r.bones) {
    if (b.name.empty()) continue;
    ++s.named;
    int best = 0;
    std::int64_t most = 0;
    for (const auto& [id, n] : hist[b.label])
      if (n > most) most = n, best = id;
    s.correct += best > 0 && name_of[best] == b.name;
  }
  double sum = 0;
  for (const auto& [id, name] : name_of) {
    const SeparatedBone* b = r.find(name);
    std::int64_t a = 0, t = 0, both = 0;
    for (std::size_t v = 0; v < mask.voxels.size(); ++v) {
      if (!mask.voxels[v]) continue;
      const bool in_a = b && r.labels.voxels[v] == b->label, in_t = truth.voxels[v] == id;
      a += in_a, t += in_t, both += in_a && in_t;
    }
    if (t < 3) continue;
    ++s.bones_in_mask;
    const double dice = 2.0 * static_cast<double>(both) / static_cast<double>(a + t);
    sum += dice;
    s.dice_08 += dice >= 0.8;
  }
  s.mean_dice = sum / s.bones_in_mask;
  std::printf("%s %s %s: named %d (correct %d), bones in mask %d, mean Dice %.3f, Dice >= 0.8: %d, %.2f s\n",
              phantom::to_string(preset).c_str(), phantom::to_string(pose).c_str(),
              landmarks ? "landmarks" : "automatic", s.named, s.correct, s.bones_in_mask, s.mean_dice, s.dice_08,
              r.seconds);
  return s;
}

// Measured 2026-12 (commit of this file): automatic tiny/tucked named 9 (8 right), sample/tucked 13 (10),
// sample/spread 10 (9); with landmarks sample/tucked 35 (31), mean Dice 0.84 over the 34 bones in the mask.
// The bounds leave a margin of a few bones so that unrelated changes of the phantom's noise pass.
TEST(BoneSeparationPhantom, AutomaticNamesAreMostlyRight) {
  for (auto [preset, pose] : {std::pair{phantom::Preset::tiny, phantom::Pose::tucked},
                              {phantom::Preset::sample, phantom::Pose::tucked},
                              {phantom::Preset::sample, phantom::Pose::spread}}) {
    const Score s = run(preset, pose, false);
    EXPECT_GE(s.correct, 8);
    EXPECT_LE(s.named - s.correct, 3);  // wrong names are rare: unnamed is the fallback
  }
}

TEST(BoneSeparationPhantom, LandmarksSeparateTheBonesInTheMask) {
  for (auto pose : {phantom::Pose::tucked, phantom::Pose::spread}) {
    const Score s = run(phantom::Preset::sample, pose, true);
    EXPECT_GE(s.correct, 24);
    EXPECT_GT(s.mean_dice, 0.80);
    EXPECT_GE(s.dice_08, 22);
  }
}

}  // namespace
}  // namespace ivorybill::rig
