// Embedded metal (thesis: "the left wing holds embedded lead"): voxels at the top of the HU range, grouped
// into pieces, and the region around them whose HU the metal corrupts — the PSF halo of the piece in 3D
// and the radial bright/dark streaks in the axial slices through it (docs/phantom.md "Metal streaks").
// Skin and bone decisions inside the region are taken from the HU interpolated along k between the
// clean slices just below and above it (rethreshold_across_region), so the pellet and its streaks
// neither enter the bone mask nor punch holes in / add specks to the skin.
// Units: mm (LPS), mm³, HU; voxel boxes in voxel index space of the volume.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

struct MetalOptions {
  // Voxels at or above are metal, HU. Bone reaches ~+1000 and bone under the brightest streak ~+1800 (+800 HU
  // streak amplitude, docs/phantom.md); lead clamps at +3071 but a 1.6 mm pellet blurred into 1.04 × 1.04 ×
  // 1.667 mm voxels peaks at ~2460 HU (sample phantom), so the level sits at 2000 HU.
  double metal_hu = 2000;
  double centre_level_hu = 1900;  // weights of the centre: HU above this (bone plus a bright streak stays below), HU
  double tissue_hu = 60;          // HU around the piece (soft tissue), for its 50% iso-level volume
  double streak_radius_mm = 12;   // in-plane reach of the streak region beyond the piece, mm
  double halo_mm = 2.5;           // 3-D reach of the PSF halo beyond the piece, mm
  std::string validate() const;   // "" when valid, else what is wrong
};

struct MetalPiece {
  glm::dvec3 centre_mm{0.0};       // mm LPS: centroid weighted by HU above centre_level_hu
  double volume_mm3 = 0;           // voxels >= (tissue_hu + max_hu) / 2 near the piece × voxel volume
  std::int64_t voxels = 0;         // voxels >= metal_hu
  double equivalent_radius_mm = 0; // radius of the sphere of that volume
  std::array<std::int64_t, 3> bbox_min{0, 0, 0}, bbox_max{0, 0, 0};  // voxel index, inclusive
  double max_hu = 0;
  nlohmann::json to_json() const;
};

struct MetalDetection {
  std::vector<MetalPiece> pieces;  // largest first
  // The corrupted region on a crop of the volume's grid (origin on a voxel of the volume): 1 metal,
  // 2 halo or streaks, 0 clean. A 1-voxel grid of 0 when there is no metal.
  LabelMap region;
  std::int64_t region_voxels = 0;
  nlohmann::json to_json() const;  // pieces, region size and box
};

// Finds metal pieces (26-connected voxels >= metal_hu) and their corrupted region.
// Throws ConfigError for invalid options.
MetalDetection detect_metal(const Volume& hu, const MetalOptions& options = {}, const ProgressCallback& progress = {});

// Re-decides `mask` (HU >= threshold_hu, on hu's grid or a crop of it) inside `region` (nonzero voxels, on
// a crop of hu's grid): per column (i, j), each run of region voxels along k takes the HU interpolated
// linearly between the voxels just below and above the run (one side only at the volume's border).
// Returns the number of mask voxels changed.
std::int64_t rethreshold_across_region(LabelMap& mask, const Volume& hu, double threshold_hu, const LabelMap& region);

}  // namespace ivorybill::volume
