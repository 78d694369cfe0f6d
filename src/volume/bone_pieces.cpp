#include "volume/bone_pieces.h"

#include <algorithm>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/bone_cavity_fill.h"
#include "volume/connected_components.h"

namespace ivorybill::volume {

nlohmann::json BonePiece::to_json() const {
  return {{"voxels", voxels},
          {"envelope_mm3", envelope_mm3},
          {"material_mm3", material_mm3},
          {"cavity_mm3", cavity_mm3},
          {"cavity_air_mm3", cavity_air_mm3},
          {"cavity_soft_tissue_mm3", cavity_soft_tissue_mm3},
          {"bbox_min_ijk", bbox_min},
          {"bbox_max_ijk", bbox_max},
          {"centroid_mm_lps", {centroid_mm.x, centroid_mm.y, centroid_mm.z}}};
}

std::vector<BonePiece> measure_bone_pieces(const LabelMap& solid, const Volume& hu, double air_tissue_hu) {
  const ImageGeometry& g = solid.geometry;
  if (!g.same_grid(hu.geometry) || hu.voxels.size() != solid.voxels.size())
    throw InvalidInputError(
        fmt::format("bone pieces: the mask ({}x{}x{}) and the HU volume ({}x{}x{}) are not on one grid", g.dims[0],
                    g.dims[1], g.dims[2], hu.geometry.dims[0], hu.geometry.dims[1], hu.geometry.dims[2]));
  const RunLabelling runs = label_runs(solid, true, Connectivity::full26);
  const std::vector<std::vector<std::size_t>> voxels =
      component_voxels(runs, std::vector<std::uint8_t>(runs.component_count, 1));
  const double voxel_mm3 = g.voxel_volume_mm3();
  const std::int64_t ni = g.dims[0], nj = g.dims[1];
  constexpr std::size_t kSamples = 64;
  std::vector<BonePiece> pieces;
  pieces.reserve(voxels.size());
  for (const auto& list : voxels) {
    BonePiece p;
    p.voxels = static_cast<std::int64_t>(list.size());
    p.bbox_min = {g.dims[0], g.dims[1], g.dims[2]};
    p.bbox_max = {-1, -1, -1};
    glm::dvec3 sum(0.0);
    std::int64_t material = 0, air = 0, soft = 0;
    const std::size_t stride = std::max<std::size_t>(1, list.size() / kSamples);
    for (std::size_t n = 0; n < list.size(); ++n) {
      const std::size_t v = list[n];
      const auto s = static_cast<std::int64_t>(v);
      const std::array<std::int64_t, 3> ijk{s % ni, (s / ni) % nj, s / (ni * nj)};
      for (int a = 0; a < 3; ++a)
        p.bbox_min[a] = std::min(p.bbox_min[a], ijk[a]), p.bbox_max[a] = std::max(p.bbox_max[a], ijk[a]);
      const glm::dvec3 x = g.index_to_physical(glm::dvec3(ijk[0], ijk[1], ijk[2]));
      sum += x;
      if (n % stride == 0 && p.sample_mm.size() < kSamples) p.sample_mm.push_back(x);
      if (solid.voxels[v] == kBoneInterior) {
        if (hu.voxels[v] < air_tissue_hu)
          ++air;
        else
          ++soft;
      } else {
        ++material;
      }
    }
    p.centroid_mm = sum / static_cast<double>(list.size());
    p.material_mm3 = static_cast<double>(material) * voxel_mm3;
    p.cavity_air_mm3 = static_cast<double>(air) * voxel_mm3;
    p.cavity_soft_tissue_mm3 = static_cast<double>(soft) * voxel_mm3;
    p.cavity_mm3 = p.cavity_air_mm3 + p.cavity_soft_tissue_mm3;
    p.envelope_mm3 = p.material_mm3 + p.cavity_mm3;
    pieces.push_back(std::move(p));
  }
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const BonePiece& a, const BonePiece& b) { return a.voxels > b.voxels; });
  return pieces;
}

}  // namespace ivorybill::volume
