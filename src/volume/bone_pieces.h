// The pieces of a solid bone mask (bone_cavity_fill.h) measured one by one: per 26-connected piece its
// envelope (material and interior), its material (cortex) and its cavity, the cavity split by the HU of its
// voxels into air (a pneumatized bone) and soft tissue (marrow, brain). Mass properties need the material and
// the cavities; a rig needs the envelope. Volumes are voxel counts times the voxel volume (mm³).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"

namespace ivorybill::volume {

struct BonePiece {
  std::int64_t voxels = 0;                        // envelope voxels
  double envelope_mm3 = 0.0;                      // material + cavity
  double material_mm3 = 0.0;                      // kBoneMaterial voxels
  double cavity_mm3 = 0.0;                        // kBoneInterior voxels
  double cavity_air_mm3 = 0.0;                    // of the cavity, voxels below the air/tissue level
  double cavity_soft_tissue_mm3 = 0.0;            // the rest of the cavity
  std::array<std::int64_t, 3> bbox_min{0, 0, 0};  // voxel index of the mask's grid, inclusive
  std::array<std::int64_t, 3> bbox_max{0, 0, 0};
  glm::dvec3 centroid_mm{0.0};        // mm, LPS, of the envelope's voxel centres
  std::vector<glm::dvec3> sample_mm;  // up to 64 envelope voxel centres spread over the piece (for naming)
  nlohmann::json to_json() const;     // without the samples
};

// `solid`: kBoneMaterial / kBoneInterior / 0; `hu` on the same grid (InvalidInputError otherwise). Cavity
// voxels with HU below air_tissue_hu count as air. Pieces are listed largest envelope first.
std::vector<BonePiece> measure_bone_pieces(const LabelMap& solid, const Volume& hu, double air_tissue_hu);

}  // namespace ivorybill::volume
