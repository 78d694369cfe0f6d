// Regular 3D images: a CT volume in Hounsfield units and label maps, with their physical geometry.
// Geometry follows DICOM/NRRD: physical point (mm, LPS) = origin + direction * (spacing ⊙ index),
// where index is the (i, j, k) voxel index, i fastest in memory, and origin is the centre of voxel 0.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill {

struct ImageGeometry {
  std::array<std::int64_t, 3> dims{0, 0, 0};  // voxels along i, j, k
  glm::dvec3 spacing{1.0, 1.0, 1.0};         // mm between voxel centres along i, j, k
  glm::dvec3 origin{0.0, 0.0, 0.0};          // mm, LPS, centre of voxel (0, 0, 0)
  glm::dmat3 direction{1.0};                 // columns: unit LPS directions of the i, j, k axes

  std::int64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
  std::size_t linear_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>((k * dims[1] + j) * dims[0] + i);
  }
  // Voxel index (may be fractional) -> physical point, mm LPS.
  glm::dvec3 index_to_physical(const glm::dvec3& ijk) const { return origin + direction * (spacing * ijk); }
  // Physical point, mm LPS -> continuous voxel index.
  glm::dvec3 physical_to_index(const glm::dvec3& p) const {
    return (glm::transpose(direction) * (p - origin)) / spacing;
  }
  double voxel_volume_mm3() const { return spacing.x * spacing.y * spacing.z; }
  bool same_grid(const ImageGeometry& o) const {
    return dims == o.dims && spacing == o.spacing && origin == o.origin && direction == o.direction;
  }
};

template <class T>
struct Image {
  ImageGeometry geometry;
  std::vector<T> voxels;  // geometry.voxel_count() values, i fastest

  T& at(std::int64_t i, std::int64_t j, std::int64_t k) { return voxels[geometry.linear_index(i, j, k)]; }
  const T& at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return voxels[geometry.linear_index(i, j, k)];
  }
};

// CT intensities in Hounsfield units. int16 holds the whole CT range (-1024 ... +3071) at half the
// memory of float: a thesis-size scan (1024 x 1024 x 515) is 1.08 GB.
using Volume = Image<std::int16_t>;
// Labels (tissue classes, bone ids, masks): one byte per voxel.
using LabelMap = Image<std::uint8_t>;

}  // namespace ivorybill
