// Measurements on rendered phantoms shared by the quick and the slow phantom tests.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <glm/glm.hpp>

#include "phantom/phantom.h"

namespace ivorybill::phantom::testing {

inline std::array<long long, tissue_count> label_counts(const LabelMap& m) {
  std::array<long long, tissue_count> c{};
  for (auto v : m.voxels) ++c[v];
  return c;
}

struct VolumeAgreement {
  double truth_mm3 = 0.0, label_mm3 = 0.0;
  double relative_error() const { return truth_mm3 > 0.0 ? (label_mm3 - truth_mm3) / truth_mm3 : 0.0; }
};

// Label-map volume (count x voxel volume) against the truth volume of one tissue.
inline VolumeAgreement agreement(const Phantom& ph, Tissue t) {
  const auto c = label_counts(ph.tissue);
  return {ph.truth["volumes"]["labels_mm3"][to_string(t)].get<double>(),
          c[static_cast<int>(t)] * ph.tissue.geometry.voxel_volume_mm3()};
}

// Tissue inside the skin surface: soft tissue, bone, patagium and metal labels against the truth's
// skin-enclosed volume less the pneumatic cavities (which are labelled air).
inline VolumeAgreement skin_agreement(const Phantom& ph) {
  const auto c = label_counts(ph.tissue);
  const long long n = c[static_cast<int>(Tissue::soft_tissue)] + c[static_cast<int>(Tissue::bone)] +
                      c[static_cast<int>(Tissue::patagium)] + c[static_cast<int>(Tissue::metal)];
  return {ph.truth["volumes"]["skin_enclosed_tissue_mm3"].get<double>(), n * ph.tissue.geometry.voxel_volume_mm3()};
}

// Length of a bone from its voxels in the bones label map: sqrt(12 * largest variance), the length of
// a uniform rod with the same second moment along its principal axis. Moments average over many voxels,
// so the measure resolves a fraction of a voxel and depends only on the bone's shape, not its pose.
inline double moment_length(const LabelMap& bones, int id) {
  const ImageGeometry& g = bones.geometry;
  glm::dvec3 sum(0.0);
  glm::dmat3 sq(0.0);
  long long n = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        if (bones.at(i, j, k) == id) {
          const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
          sum += p;
          sq += glm::outerProduct(p, p);
          ++n;
        }
  if (n < 2) return 0.0;
  const glm::dvec3 mean = sum / double(n);
  const glm::dmat3 cov = sq / double(n) - glm::outerProduct(mean, mean);
  glm::dvec3 v(1.0, 0.7, 0.3);  // power iteration for the largest eigenvalue
  for (int it = 0; it < 200; ++it) v = glm::normalize(cov * v);
  return std::sqrt(12.0 * glm::dot(v, cov * v));
}

}  // namespace ivorybill::phantom::testing
