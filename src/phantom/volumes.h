// Tissue volumes of a PartSet, integrated from the signed distances on an adaptive octree that knows
// nothing of any scan grid (so the truth is a property of the specimen). A cell is uniform when no part
// boundary can cross it (|d| at its centre exceeds its half-diagonal, valid because every part distance
// is Lipschitz-1); uniform cells take the label of their centre, others are split down to `leaf_mm`,
// where the leaf's centre label counts for the whole leaf. Volumes are mm^3.
#pragma once

#include <array>
#include <vector>

#include "core/progress.h"
#include "phantom/model.h"

namespace ivorybill::phantom {

struct VolumeIntegrationOptions {
  double leaf_mm = 0.125;  // edge of the smallest cells (mm); root cells are leaf_mm * 2^levels
  int levels = 5;          // root cell edge = leaf_mm * 2^levels (4 mm by default)
};

struct TissueVolumes {
  std::array<double, tissue_count> tissue{};  // per Tissue label, excluding air (tissue[0] holds the
                                              // pneumatic cavity air inside the skin)
  double skin_enclosed = 0.0;                 // inside the skin surface (cavities included)
  double bone_enclosed = 0.0;                 // inside the outer bone surfaces (cavities included)
  std::vector<double> per_bone;               // indexed by bone id (0 unused)
  // The same integrals with leaves twice as large; |fine - coarse| bounds the error of the fine result
  // (midpoint-rule error falls with the leaf size).
  std::array<double, tissue_count> tissue_coarse{};
  double skin_enclosed_coarse = 0.0, bone_enclosed_coarse = 0.0;
  double leaf_mm = 0.0;
  long long leaf_cells = 0;  // number of leaf evaluations (cost)
};

TissueVolumes integrate_volumes(const PartSet& parts, int max_bone_id, const VolumeIntegrationOptions& options,
                                const ProgressCallback& progress = {});

}  // namespace ivorybill::phantom
