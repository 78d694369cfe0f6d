// A small scan with real work in it for pipeline, cache and sweep tests: a ball of soft tissue (40 HU,
// radius 14 voxels) round a ball of bone (700 HU, radius 6) in air, 40 x 38 x 36 voxels of 1 mm, and a
// reconstruction pipeline for it without pictures. Header-only: include it in test executables that
// link ivorybill_io.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>

#include "core/image.h"
#include "io/nrrd_writer.h"

namespace ivorybill::testing {

inline void write_ball_scan(const std::filesystem::path& nrrd) {
  Volume v;
  v.geometry.dims = {40, 38, 36};
  v.voxels.resize(40 * 38 * 36);
  for (int k = 0; k < 36; ++k)
    for (int j = 0; j < 38; ++j)
      for (int i = 0; i < 40; ++i) {
        const double r = std::hypot(i - 19.5, j - 18.5, k - 17.5);
        v.at(i, j, k) = static_cast<std::int16_t>(r < 6 ? 700 : r < 14 ? 40 : -1000);
      }
  io::write_nrrd(nrrd, v);
}

// The pipeline file's text for `scan.nrrd` beside it: load, hu_statistics, thresholds (set), skin_mask,
// bone_mask, skin_surface, skeleton_surface and, when asked, surface_metrics.
inline std::string ball_pipeline(const std::string& skin_surface_options = "{}", bool metrics = true) {
  return "pipeline: ball\ninput: scan.nrrd\nstages:\n  load: {}\n  hu_statistics: {}\n"
         "  thresholds: {air_tissue_hu: -480, tissue_bone_hu: 370}\n  skin_mask: {}\n  bone_mask: {}\n"
         "  skin_surface: " + skin_surface_options + "\n  skeleton_surface: {}\n" +
         (metrics ? "  surface_metrics: {}\n" : "");
}

}  // namespace ivorybill::testing
