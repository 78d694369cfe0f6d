// The neighbours of a voxel on a grid: the 6 that share a face or the 26 that share a face, an edge or a
// corner. Every voxel walk in the project (flood fills, fronts, Dijkstra over the grid, neighbour counts)
// visits neighbours through this one helper, in one fixed order: k slowest, then j, then i (increasing
// linear index), so that breadth-first fronts and tie-breaks do not depend on the caller.
// Indices: voxel index (i, j, k) and the linear index i + ni (j + nj k) of ImageGeometry::linear_index.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "core/image.h"

namespace ivorybill::volume {

enum class Connectivity {
  faces6,  // voxels sharing a face
  full26,  // voxels sharing a face, an edge or a corner
};

// One neighbour offset: the index step (di, dj, dk) and its linear-index step on the grid.
struct NeighbourOffset {
  int di = 0, dj = 0, dk = 0;
  std::int64_t step = 0;
};

class VoxelNeighbours {
 public:
  VoxelNeighbours(const std::array<std::int64_t, 3>& dims, Connectivity connectivity);
  explicit VoxelNeighbours(const ImageGeometry& grid, Connectivity connectivity = Connectivity::full26)
      : VoxelNeighbours(grid.dims, connectivity) {}

  std::size_t size() const { return count_; }  // 6 or 26
  const NeighbourOffset& offset(std::size_t n) const { return offsets_[n]; }
  // Length of offset n in mm on a grid with this spacing (index axes, not rotated: the grid's direction
  // matrix is orthonormal).
  double length_mm(std::size_t n, const glm::dvec3& spacing) const;

  std::array<std::int64_t, 3> ijk(std::size_t v) const {
    const auto s = static_cast<std::int64_t>(v);
    return {s % ni_, (s / ni_) % nj_, s / (ni_ * nj_)};
  }

  // Calls visit(w, n) for every neighbour w (linear index) of voxel (i, j, k) that lies on the grid; n is
  // the offset's number (0 … size() − 1), in offset order.
  template <class Visit>
  void for_each(std::int64_t i, std::int64_t j, std::int64_t k, Visit&& visit) const {
    const auto v = (k * nj_ + j) * ni_ + i;
    const bool interior = i > 0 && j > 0 && k > 0 && i + 1 < ni_ && j + 1 < nj_ && k + 1 < nk_;
    for (std::size_t n = 0; n < count_; ++n) {
      const NeighbourOffset& o = offsets_[n];
      if (!interior) {
        const std::int64_t x = i + o.di, y = j + o.dj, z = k + o.dk;
        if (x < 0 || y < 0 || z < 0 || x >= ni_ || y >= nj_ || z >= nk_) continue;
      }
      visit(static_cast<std::size_t>(v + o.step), n);
    }
  }
  template <class Visit>
  void for_each(std::size_t v, Visit&& visit) const {
    const auto c = ijk(v);
    for_each(c[0], c[1], c[2], std::forward<Visit>(visit));
  }
  // True when pred(w) holds for some neighbour w of voxel v (stops at the first).
  template <class Pred>
  bool any_of(std::size_t v, Pred&& pred) const {
    const auto c = ijk(v);
    const bool interior = c[0] > 0 && c[1] > 0 && c[2] > 0 && c[0] + 1 < ni_ && c[1] + 1 < nj_ && c[2] + 1 < nk_;
    for (std::size_t n = 0; n < count_; ++n) {
      const NeighbourOffset& o = offsets_[n];
      if (!interior) {
        const std::int64_t x = c[0] + o.di, y = c[1] + o.dj, z = c[2] + o.dk;
        if (x < 0 || y < 0 || z < 0 || x >= ni_ || y >= nj_ || z >= nk_) continue;
      }
      if (pred(static_cast<std::size_t>(static_cast<std::int64_t>(v) + o.step))) return true;
    }
    return false;
  }

 private:
  std::array<NeighbourOffset, 26> offsets_{};
  std::size_t count_ = 0;
  std::int64_t ni_ = 0, nj_ = 0, nk_ = 0;
};

}  // namespace ivorybill::volume
