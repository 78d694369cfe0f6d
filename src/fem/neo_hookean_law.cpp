#include "fem/neo_hookean_law.h"

#include <cmath>

#include <Eigen/LU>

namespace ivorybill::fem {

namespace {

inline int flat(int i, int J) { return i + 3 * J; }

}  // namespace

double neo_hookean_energy_density(const NeoHookean& m, const Eigen::Matrix3d& F) {
  const double J = F.determinant();
  const double i1bar = std::pow(J, -2.0 / 3.0) * F.squaredNorm();  // tr(F^T F) = |F|^2
  return m.c10_mpa * (i1bar - 3.0) + (J - 1.0) * (J - 1.0) / m.d1_per_mpa;
}

// P = mu J^(-2/3) (F - (I1 / 3) F^-T) + K (J - 1) J F^-T, from dJ/dF = J F^-T and d tr(C)/dF = 2 F.
Eigen::Matrix3d neo_hookean_first_piola(const NeoHookean& m, const Eigen::Matrix3d& F) {
  const double mu = m.shear_modulus_mpa(), K = m.bulk_modulus_mpa();
  const double J = F.determinant();
  const Eigen::Matrix3d H = F.inverse().transpose();
  const double i1 = F.squaredNorm();
  return mu * std::pow(J, -2.0 / 3.0) * (F - i1 / 3.0 * H) + K * (J - 1.0) * J * H;
}

// Differentiating P with dH_iJ = -H_iL dF_kL H_kJ (H = F^-T) and dJ = J H : dF gives
//   A_iJkL = mu J^(-2/3) [ d_ik d_JL - 2/3 (F_iJ H_kL + H_iJ F_kL) + 2/9 I1 H_iJ H_kL + 1/3 I1 H_iL H_kJ ]
//          + K J (2 J - 1) H_iJ H_kL - K J (J - 1) H_iL H_kJ,
// symmetric in (iJ) <-> (kL) as the Hessian of an energy must be.
Matrix9d neo_hookean_tangent(const NeoHookean& m, const Eigen::Matrix3d& F) {
  const double mu = m.shear_modulus_mpa(), K = m.bulk_modulus_mpa();
  const double J = F.determinant();
  const Eigen::Matrix3d H = F.inverse().transpose();
  const double i1 = F.squaredNorm();
  const double s = mu * std::pow(J, -2.0 / 3.0);
  const double volumetric_hh = K * J * (2.0 * J - 1.0), volumetric_swap = -K * J * (J - 1.0);
  Matrix9d A;
  for (int i = 0; i < 3; ++i)
    for (int Jc = 0; Jc < 3; ++Jc)
      for (int k = 0; k < 3; ++k)
        for (int L = 0; L < 3; ++L) {
          const double hh = H(i, Jc) * H(k, L), swapped = H(i, L) * H(k, Jc);
          double a = (i == k && Jc == L) ? 1.0 : 0.0;
          a += -2.0 / 3.0 * (F(i, Jc) * H(k, L) + H(i, Jc) * F(k, L)) + 2.0 / 9.0 * i1 * hh + i1 / 3.0 * swapped;
          A(flat(i, Jc), flat(k, L)) = s * a + volumetric_hh * hh + volumetric_swap * swapped;
        }
  return A;
}

Eigen::Matrix3d neo_hookean_cauchy(const NeoHookean& m, const Eigen::Matrix3d& F) {
  return neo_hookean_first_piola(m, F) * F.transpose() / F.determinant();
}

}  // namespace ivorybill::fem
