// Connected components of a binary mask and removal of small islands (thesis ch. 4). A bird skeleton in
// CT is many separate pieces (skull, vertebrae, ribs, wing and leg bones, sesamoids), so removal keeps every
// component at or above a physical size instead of keeping the largest region only.
//
// Labelling works on row runs (maximal runs of equal value along i) joined with a lock-free union-find,
// in parallel over slices: the body is a small fraction of a CT volume, so there are far fewer runs than
// voxels, and one pass over the bytes (skipping 8 at a time through uniform stretches) dominates the cost.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"
#include "volume/voxel_neighbours.h"

namespace ivorybill::volume {

// A maximal run of voxels i0 <= i < i1 in one row (j, k) that all have the labelled value.
struct VoxelRun {
  std::int32_t i0 = 0, i1 = 0;
};

// The runs of a label map and the component of each run.
struct RunLabelling {
  std::int64_t ni = 0, nj = 0, nk = 0;
  std::vector<std::int64_t> row_first;   // nj * nk + 1 offsets into runs; row index = k * nj + j
  std::vector<VoxelRun> runs;            // row by row, increasing i within a row
  std::vector<std::uint32_t> component;  // per run: component 0 … component_count − 1, numbered in scan order
  std::uint32_t component_count = 0;
};

// Labels the voxels whose value is nonzero (foreground = true) or zero (foreground = false).
RunLabelling label_runs(const LabelMap& mask, bool foreground, Connectivity connectivity,
                        const ProgressCallback& progress = {});

// Per voxel (linear index) its component number in `l`, or −1 where the labelled value is absent.
std::vector<std::int32_t> voxel_components(const RunLabelling& l);
// Voxel count per component.
std::vector<std::int64_t> component_voxel_counts(const RunLabelling& l);
// Per component 1 when one of its voxels lies on a face of the volume (the component reaches outside).
std::vector<std::uint8_t> border_components(const RunLabelling& l);
// Sets `value` on the voxels of every component c with wanted[c] != 0 (`out` holds the labelled map's voxel
// count; the other voxels keep theirs): a mask of chosen components without a per-voxel component array.
void paint_components(const RunLabelling& l, const std::vector<std::uint8_t>& wanted, std::uint8_t value,
                      std::vector<std::uint8_t>& out);
// The voxels (linear index, increasing) of each component c with wanted[c] != 0; the other lists stay empty.
std::vector<std::vector<std::size_t>> component_voxels(const RunLabelling& l, const std::vector<std::uint8_t>& wanted);

struct ComponentStats {
  std::int64_t voxel_count = 0;
  double volume_mm3 = 0;
  std::array<std::int64_t, 3> bbox_min{0, 0, 0};  // voxel index, inclusive
  std::array<std::int64_t, 3> bbox_max{0, 0, 0};  // voxel index, inclusive
  glm::dvec3 centroid_mm{0.0};                    // mm, LPS (mean of the voxel centres)
  bool kept = true;
  nlohmann::json to_json() const;
};

// 26-connected components of the nonzero voxels, largest first.
std::vector<ComponentStats> component_stats(const LabelMap& mask, const ProgressCallback& progress = {});

struct IslandRemoval {
  int kept = 0, removed = 0;               // component counts
  double kept_mm3 = 0, removed_mm3 = 0;    // total volume, mm³
  double min_volume_mm3 = 0;               // the size limit used
  std::vector<ComponentStats> components;  // every component, largest first, with its `kept` flag
  // Counts, volumes, every kept component and the largest removed ones (the full list can be thousands of
  // noise specks).
  nlohmann::json to_json() const;
};

// Sets to 0 every 26-connected component of nonzero voxels whose volume (voxel count × voxel volume) is
// below min_volume_mm3, keeping all others; min_volume_mm3 = 0 keeps everything (statistics only).
// Throws ConfigError for a negative or non-finite limit, InvalidInputError for an empty mask.
IslandRemoval remove_small_components(LabelMap& mask, double min_volume_mm3, const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
