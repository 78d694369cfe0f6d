// Golden-image comparison, as VTK's regression images do it: a fresh render is compared with a stored
// baseline PNG under a tolerance, because OpenGL renders (Mesa llvmpipe, other drivers, other FreeType
// builds) may move a few edge pixels by a few levels without anything being wrong.
//
// A pixel differs when any of its channels differs by more than `channel_tolerance` 8-bit levels; the
// comparison fails when more than `max_fraction_differing` of the pixels differ, or when the sizes differ.
// On failure the rendered picture and the yellow-scale difference (image_difference.h) are written to
// `failure_dir` and named in the message, so a failing CI run leaves something to look at.
#pragma once

#include <filesystem>
#include <string>

#include "qa/image_difference.h"

namespace ivorybill::qa {

struct GoldenOptions {
  int channel_tolerance = 16;             // levels 0..255 a channel may move and still count as equal
  double max_fraction_differing = 0.005;  // 0..1, fraction of pixels allowed to differ (0.5 %)
  // Where the rendered copy and the difference picture go on failure; empty: next to `rendered`.
  std::filesystem::path failure_dir;
  bool update = false;           // write `rendered` over the baseline instead of comparing (regeneration)
  std::string validate() const;  // empty when usable
};

enum class GoldenOutcome {
  matched,           // within tolerance
  differs,           // same size, too many pixels differ
  size_mismatch,     // rendered and baseline sizes differ
  missing_baseline,  // no baseline file yet
  baseline_written,  // update mode: the baseline was (re)written
};

struct GoldenComparison {
  GoldenOutcome outcome = GoldenOutcome::missing_baseline;
  ImageDifference difference;             // filled when the sizes agree
  std::filesystem::path rendered_copy;    // written on failure (empty otherwise)
  std::filesystem::path difference_png;   // written when outcome == differs (empty otherwise)
  std::string message;                    // one paragraph: baseline, numbers, paths, what to do
  bool passed() const { return outcome == GoldenOutcome::matched || outcome == GoldenOutcome::baseline_written; }
};

// True when the environment variable IVORYBILL_UPDATE_GOLDEN is "1": tests then write baselines.
bool golden_update_requested();

// Compares the PNG `rendered` with the PNG `baseline`. Throws ConfigError for bad options, IOError when a
// file cannot be read or written; a missing baseline is an outcome, not an exception.
GoldenComparison compare_with_golden(const std::filesystem::path& rendered, const std::filesystem::path& baseline,
                                     const GoldenOptions& options = {});

}  // namespace ivorybill::qa
