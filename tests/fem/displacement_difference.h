// How far one displacement field is from a reference one: |a - reference| / |reference| over all nodes'
// components (the relative L2 difference the comparisons with ccx report).
#pragma once

#include <cmath>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::fem::testing {

inline double relative_l2_difference(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& reference) {
  double diff = 0.0, norm = 0.0;
  for (std::size_t n = 0; n < reference.size(); ++n) {
    const glm::dvec3 d = a[n] - reference[n];
    diff += glm::dot(d, d);
    norm += glm::dot(reference[n], reference[n]);
  }
  return std::sqrt(diff / norm);
}

}  // namespace ivorybill::fem::testing
