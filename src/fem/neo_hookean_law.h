// The compressible neo-Hookean law of CalculiX's *HYPERELASTIC, NEO HOOKE, as functions of the deformation
// gradient F: the strain energy density
//   W = C10 (I1bar - 3) + (J - 1)^2 / D1,   I1bar = J^(-2/3) tr(F^T F),   J = det F
// (CalculiX User's Manual 2.20, "Hyperelastic materials"), its first Piola-Kirchhoff stress P = dW/dF, the
// tangent dP/dF, and the Cauchy stress sigma = P F^T / J = (mu / J) dev(bbar) + K (J - 1) I with mu = 2 C10,
// K = 2 / D1 and bbar = J^(-2/3) F F^T. The built-in solver minimises the integral of W; using ccx's energy
// exactly is what makes its answers comparable with ccx's to the solvers' tolerances.
#pragma once

#include <Eigen/Core>

#include "fem/fem_model.h"

namespace ivorybill::fem {

using Matrix9d = Eigen::Matrix<double, 9, 9>;

// F, P and the tangent index their 3 x 3 entries (i, J) as i + 3 J, Eigen's column-major order, so
// tangent(i + 3 J, k + 3 L) = dP_iJ / dF_kL. Every function requires det F > 0 (the energy is not defined
// otherwise); the solver never evaluates an inverted element.
double neo_hookean_energy_density(const NeoHookean& material, const Eigen::Matrix3d& F);
Eigen::Matrix3d neo_hookean_first_piola(const NeoHookean& material, const Eigen::Matrix3d& F);
Matrix9d neo_hookean_tangent(const NeoHookean& material, const Eigen::Matrix3d& F);
Eigen::Matrix3d neo_hookean_cauchy(const NeoHookean& material, const Eigen::Matrix3d& F);

}  // namespace ivorybill::fem
