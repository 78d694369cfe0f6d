// Synthetic CT volumes with known answers for the windowing, threshold and mask tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "core/image.h"

namespace ivorybill::volume::testing {

// A grid of n voxels per axis centred on the origin (mm, LPS), anisotropic spacing.
inline ImageGeometry centred_grid(std::array<std::int64_t, 3> dims, glm::dvec3 spacing) {
  ImageGeometry g;
  g.dims = dims;
  g.spacing = spacing;
  g.origin = -0.5 * spacing * glm::dvec3(dims[0] - 1, dims[1] - 1, dims[2] - 1);
  return g;
}

// HU of a step edge from inside_hu to outside_hu at distance 0, blurred by a Gaussian of sigma_mm
// (the 1-D profile across a smooth surface whose radius is large against the blur).
inline double blurred_step(double signed_distance_mm, double inside_hu, double outside_hu, double sigma_mm) {
  const double inside_fraction = 0.5 * std::erfc(signed_distance_mm / (std::sqrt(2.0) * sigma_mm));
  return outside_hu + (inside_hu - outside_hu) * inside_fraction;
}

// Concentric spheres: tissue of radius outer_mm (+60 HU, the phantom's soft tissue) in air (−1000), and
// optionally bone of radius inner_mm (+1000) at the centre; edges blurred by sigma_mm; Gaussian noise.
inline Volume blurred_spheres(double outer_mm, double inner_mm, double sigma_mm, double noise_hu = 0,
                              std::array<std::int64_t, 3> dims = {64, 64, 44}, glm::dvec3 spacing = {0.5, 0.5, 0.8}) {
  Volume v;
  v.geometry = centred_grid(dims, spacing);
  v.voxels.resize(static_cast<std::size_t>(v.geometry.voxel_count()));
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_hu > 0 ? noise_hu : 1.0);
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        const double r = glm::length(v.geometry.index_to_physical(glm::dvec3(i, j, k)));
        double hu = blurred_step(r - outer_mm, 60, -1000, sigma_mm);
        if (inner_mm > 0) hu += blurred_step(r - inner_mm, 1000, 60, sigma_mm) - 60;
        if (noise_hu > 0) hu += noise(rng);
        v.at(i, j, k) = static_cast<std::int16_t>(std::lround(std::clamp(hu, -1024.0, 3071.0)));
      }
  return v;
}

inline LabelMap empty_mask(std::array<std::int64_t, 3> dims, glm::dvec3 spacing = {1, 1, 1}) {
  LabelMap m;
  m.geometry.dims = dims;
  m.geometry.spacing = spacing;
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  return m;
}

inline std::int64_t count_nonzero(const LabelMap& m) {
  std::int64_t n = 0;
  for (auto v : m.voxels) n += v != 0;
  return n;
}

}  // namespace ivorybill::volume::testing
