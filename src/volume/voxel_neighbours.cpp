#include "volume/voxel_neighbours.h"

#include <cstdlib>

#include <glm/glm.hpp>

namespace ivorybill::volume {

VoxelNeighbours::VoxelNeighbours(const std::array<std::int64_t, 3>& dims, Connectivity connectivity)
    : ni_(dims[0]), nj_(dims[1]), nk_(dims[2]) {
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const int order = std::abs(di) + std::abs(dj) + std::abs(dk);
        if (order == 0 || (connectivity == Connectivity::faces6 && order > 1)) continue;
        offsets_[count_++] = {di, dj, dk, (dk * nj_ + dj) * ni_ + di};
      }
}

double VoxelNeighbours::length_mm(std::size_t n, const glm::dvec3& spacing) const {
  const NeighbourOffset& o = offsets_[n];
  return glm::length(glm::dvec3(o.di, o.dj, o.dk) * spacing);
}

}  // namespace ivorybill::volume
