// What a displacement field does to each tetrahedron: the volume ratio J, the Green-Lagrange strain
// E = (F^T F - I) / 2, the Cauchy stress of the element's neo-Hookean material, the principal stretches
// (square roots of the eigenvalues of F^T F) and the von Mises stress. The quantities the QA colours the
// membrane by and the tests compare with CalculiX's *EL PRINT (S is Cauchy, E is Lagrange strain there too).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "fem/fem_model.h"

namespace ivorybill::fem {

struct ElementField {
  double volume_ratio = 1.0;  // J = det F
  Eigen::Matrix3d green_lagrange_strain = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d cauchy_stress_mpa = Eigen::Matrix3d::Zero();
  Eigen::Vector3d principal_stretch = Eigen::Vector3d::Ones();  // ascending
  double von_mises_mpa = 0.0;
};

// One field per tetrahedron; `displacement_mm` has one vector per node. Requires a validated model.
std::vector<ElementField> element_fields(const FemModel& model, const std::vector<glm::dvec3>& displacement_mm);

// A per-tetrahedron value at the nodes: each node's mean over the tetrahedra it belongs to (`unused` at a node of
// none), for pictures and point arrays that need values at the nodes.
std::vector<double> node_means(const FemModel& model, const std::vector<double>& per_tet, double unused = 0.0);

}  // namespace ivorybill::fem
