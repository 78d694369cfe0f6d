// Two runs side by side (for example two thresholds, two methods, or today's run against last month's):
// both runs' stage times and peak RSS in one chart (two bars per stage, also out/stages.png and .svg),
// the configuration keys that differ, every metric of both with the difference, and each picture the
// two reports share shown A | B | their yellow-scale difference (thesis fig. 6.22), with the share of
// pixels that changed. Written to its own folder with copies of the pictures, so it travels as one unit.
#pragma once

#include <filesystem>

namespace ivorybill::qa {

struct RunComparisonResult {
  std::filesystem::path page;  // out/index.html
  int differing_config_keys = 0;
  int compared_images = 0;
};

// Throws IOError when a directory has no manifest.json, IOError/InvalidInputError for unreadable files.
RunComparisonResult write_run_comparison(const std::filesystem::path& run_a, const std::filesystem::path& run_b,
                                         const std::filesystem::path& out);

}  // namespace ivorybill::qa
