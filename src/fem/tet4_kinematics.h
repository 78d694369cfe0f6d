// The linear tetrahedron's kinematics, shared by the built-in solver and the element fields: the reference
// gradients of the four shape functions (constant over a C3D4 element, one integration point as CalculiX's),
// the deformation gradient of a displacement field, and each element's material.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "fem/fem_model.h"

namespace ivorybill::fem {

struct Tet4Reference {
  Eigen::Matrix<double, 4, 3> shape_gradient;  // row a: grad_X N_a
  double volume = 0.0;                         // mm^3, reference
};

// Requires a validated model (positive tetrahedra).
std::vector<Tet4Reference> tet4_references(const FemModel& model);

// F = I + sum_a u_a (x) grad N_a, from displacements rather than positions so that a small strain far from
// the origin keeps its digits.
Eigen::Matrix3d deformation_gradient(const Tet4Reference& reference, const Tet4& tet,
                                     const std::vector<glm::dvec3>& displacement_mm);

// The material of each tetrahedron (validate guarantees one element set per tetrahedron).
std::vector<const NeoHookean*> element_materials(const FemModel& model);

}  // namespace ivorybill::fem
