// Feather removal on the sample phantom (docs/phantom.md) against the truth labels. The truth skin is the
// tissue inside the skin surface: soft tissue, bone, patagium and metal labels plus the cavities they
// enclose (hole-filled, as the skin mask is); feathers are outside it.
#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/fill_holes.h"
#include "volume/mask_overlap.h"
#include "volume/thin_structure_removal.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

namespace ivorybill::volume {
namespace {

using phantom::Tissue;

struct Scores {
  double dice_before = 0, dice_after = 0;
  double feather_left = 0, feather_left_before = 0;  // fraction of truth feather voxels in the mask
  double patagium_kept = 0, patagium_before = 0;     // fraction of truth patagium voxels in the mask
  double removed_mm3 = 0, seconds = 0;
};

Scores run(phantom::Pose pose, phantom::Preset preset = phantom::Preset::sample, ThinStructureOptions o = {}) {
  phantom::PhantomOptions po;
  po.preset = preset;
  po.pose = pose;
  po.feathers = true;
  const phantom::Phantom ph = phantom::make_phantom(po);
  const ThresholdSuggestion t = suggest_thresholds(ph.ct, ThresholdSuggestionOptions{});
  LabelMap full = threshold_mask(ph.ct, t.air_tissue_hu);
  fill_holes(full);
  remove_small_components(full, 50);
  const IndexBox box = *nonzero_bounds(full, 2);
  LabelMap mask = crop(full, box);
  const LabelMap before = mask;

  LabelMap truth_full;
  truth_full.geometry = ph.tissue.geometry;
  truth_full.voxels.resize(ph.tissue.voxels.size());
  for (std::size_t n = 0; n < ph.tissue.voxels.size(); ++n) {
    const auto v = static_cast<Tissue>(ph.tissue.voxels[n]);
    truth_full.voxels[n] = v == Tissue::soft_tissue || v == Tissue::bone || v == Tissue::patagium || v == Tissue::metal;
  }
  fill_holes(truth_full);
  const LabelMap truth = crop(truth_full, box);
  const LabelMap tissue = crop(ph.tissue, box);

  o.air_hu = t.air_peak_hu;
  o.tissue_hu = t.tissue_peak_hu;
  const auto t0 = std::chrono::steady_clock::now();
  const ThinStructureResult r = remove_thin_structures(ph.ct, mask, o);
  Scores s;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.removed_mm3 = r.removed_mm3;
  auto dice = [&](const LabelMap& m) { return volume::dice_coefficient(m, truth); };
  auto fraction_in = [&](const LabelMap& m, Tissue label) {
    return volume::fraction_of_label_in(m, tissue, static_cast<std::uint8_t>(label));
  };
  s.dice_before = dice(before);
  s.dice_after = dice(mask);
  s.feather_left_before = fraction_in(before, Tissue::feather);
  s.feather_left = fraction_in(mask, Tissue::feather);
  s.patagium_kept = fraction_in(mask, Tissue::patagium);
  s.patagium_before = fraction_in(before, Tissue::patagium);
  std::printf(
      "pose %s: dice %.4f -> %.4f, feather voxels in mask %.2f%% -> %.2f%%, patagium kept %.2f%%, "
      "removed %.0f mm3 (%d seeds, %d islands), %.2f s; %s\n",
      phantom::to_string(pose).c_str(), s.dice_before, s.dice_after, 100 * s.feather_left_before, 100 * s.feather_left,
      100 * s.patagium_kept, s.removed_mm3, static_cast<int>(r.seed_voxels), r.islands, s.seconds,
      r.to_json().dump().c_str());
  return s;
}

// Accuracy targets: Dice >= 0.98, at most 2% of the truth feather voxels left, at least 95% of the
// truth patagium kept. The skin threshold alone keeps only ~93% of the patagium (a 1.2 mm sheet in
// 1.04 × 1.04 × 1.667 mm voxels falls below it in places); step 6 adds those voxels back. The bounds below
// are regression bounds a little outside what the method reaches (measured: see the printed line).
TEST(ThinStructurePhantom, SampleTucked) {
  const Scores s = run(phantom::Pose::tucked);
  EXPECT_GE(s.dice_after, 0.995);  // measured 0.9966 (0.9895 before)
  EXPECT_GT(s.dice_after, s.dice_before);
  EXPECT_LE(s.feather_left, 0.015);  // measured 0.96% (from 60.0%; 37.5% before the second pass)
  EXPECT_GE(s.patagium_kept, 0.98);  // measured 99.21% (the threshold kept 93.18%)
}

TEST(ThinStructurePhantom, SampleSpread) {
  const Scores s = run(phantom::Pose::spread);
  EXPECT_GE(s.dice_after, 0.995);  // measured 0.9953 (0.9949 before; 0.9963 without step 6)
  EXPECT_GT(s.dice_after, s.dice_before);
  EXPECT_LE(s.feather_left, 0.02);    // measured 1.56% (from 11.9%; 5.75% before the second pass)
  EXPECT_GE(s.patagium_kept, 0.975);  // measured 98.65% (the threshold kept 92.64%)
}

}  // namespace
}  // namespace ivorybill::volume

namespace ivorybill::volume {
namespace {
// The medium preset (512 × 512 × 258, half the thesis resolution): run by hand with
// --gtest_also_run_disabled_tests (about 20 s). Measured with the second pass: tucked Dice 0.9882 -> 0.9986,
// feathers in the mask 74.2% -> 0.40%, patagium kept 99.2%; spread Dice 0.9913 -> 0.9977, feathers
// 44.5% -> 1.24%, patagium kept 98.5% (before it: tucked 0.9957, 22.1%; spread 0.9969, 6.8%).
TEST(ThinStructurePhantom, DISABLED_MediumTuckedAndSpread) {
  for (auto pose : {phantom::Pose::tucked, phantom::Pose::spread}) {
    const Scores s = run(pose, phantom::Preset::medium);
    EXPECT_GE(s.dice_after, 0.995);
    EXPECT_LE(s.feather_left, 0.02);
    EXPECT_GE(s.patagium_kept, s.patagium_before - 0.002);
  }
}
}  // namespace
}  // namespace ivorybill::volume

namespace ivorybill::volume {
namespace {
// The thesis preset (1024 × 1024 × 515): run by hand with --gtest_also_run_disabled_tests (~3 min, ~5 GB), or
// on the files of `ivorybill phantom --preset thesis --feathers` with build/bench/feather_removal_bench.
// Measured: Dice 0.9861 -> 0.9991, feathers in the mask 92.1% -> 0.48%, patagium kept 99.62% (without peeling
// the body's surface layer in step 5: Dice 0.9975, feathers 11.2%: the arm's surface, sheet-thin along its
// tangents at 0.26 mm voxels, joined the stacked remiges to the patagium in one kept piece).
TEST(ThinStructurePhantom, DISABLED_ThesisTucked) {
  const Scores s = run(phantom::Pose::tucked, phantom::Preset::thesis);
  EXPECT_GE(s.dice_after, 0.995);
  EXPECT_LE(s.feather_left, 0.02);
  EXPECT_GE(s.patagium_kept, 0.95);
}
}  // namespace
}  // namespace ivorybill::volume
