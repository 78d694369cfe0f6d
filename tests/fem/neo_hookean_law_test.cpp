// The neo-Hookean law against its own definition and closed forms: the stress is the energy's derivative and
// the tangent the stress's (central differences), a rigid rotation has no stress, and a homogeneous stretch
// gives CalculiX's closed-form Cauchy stress.
#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "fem/neo_hookean_law.h"

namespace ivorybill::fem {
namespace {

const NeoHookean kSkin{"SKIN", 0.1, 0.4, "[E] test"};  // mu 0.2 MPa, K 5 MPa

Eigen::Matrix3d general_deformation() {
  Eigen::Matrix3d F;
  F << 1.3, 0.2, -0.1, 0.05, 0.8, 0.3, -0.2, 0.1, 1.1;
  return F;
}

TEST(NeoHookeanLaw, StressIsTheDerivativeOfTheEnergy) {
  const Eigen::Matrix3d F = general_deformation();
  const Eigen::Matrix3d P = neo_hookean_first_piola(kSkin, F);
  const double h = 1e-6;
  double worst = 0.0;
  for (int k = 0; k < 9; ++k) {
    Eigen::Matrix3d Fp = F, Fm = F;
    Fp.data()[k] += h;
    Fm.data()[k] -= h;
    const double fd = (neo_hookean_energy_density(kSkin, Fp) - neo_hookean_energy_density(kSkin, Fm)) / (2 * h);
    worst = std::max(worst, std::abs(fd - P.data()[k]));
  }
  EXPECT_LT(worst / P.cwiseAbs().maxCoeff(), 1e-8);
}

TEST(NeoHookeanLaw, TangentIsTheDerivativeOfTheStressAndSymmetric) {
  const Eigen::Matrix3d F = general_deformation();
  const Matrix9d A = neo_hookean_tangent(kSkin, F);
  const double h = 1e-6;
  double worst = 0.0;
  for (int k = 0; k < 9; ++k) {
    Eigen::Matrix3d Fp = F, Fm = F;
    Fp.data()[k] += h;
    Fm.data()[k] -= h;
    const Eigen::Matrix3d dP = (neo_hookean_first_piola(kSkin, Fp) - neo_hookean_first_piola(kSkin, Fm)) / (2 * h);
    for (int i = 0; i < 9; ++i) worst = std::max(worst, std::abs(dP.data()[i] - A(i, k)));
  }
  EXPECT_LT(worst / A.cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((A - A.transpose()).cwiseAbs().maxCoeff(), 1e-12 * A.cwiseAbs().maxCoeff());
}

TEST(NeoHookeanLaw, RigidRotationHasNoStressOrEnergy) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  EXPECT_NEAR(neo_hookean_energy_density(kSkin, R), 0.0, 1e-14);
  EXPECT_LT(neo_hookean_cauchy(kSkin, R).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(neo_hookean_first_piola(kSkin, R).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(NeoHookeanLaw, UniaxialStretchGivesCalculixClosedFormStress) {
  // F = diag(l, 1, 1): sigma11 = (2 mu / 3) l^(-5/3) (l^2 - 1) + K (l - 1), sigma22 = -(mu / 3) l^(-5/3) (l^2 - 1)
  // + K (l - 1).
  const double l = 1.5, mu = kSkin.shear_modulus_mpa(), K = kSkin.bulk_modulus_mpa();
  const Eigen::Matrix3d s = neo_hookean_cauchy(kSkin, Eigen::Vector3d(l, 1, 1).asDiagonal());
  const double s11 = 2 * mu / 3 * std::pow(l, -5.0 / 3) * (l * l - 1) + K * (l - 1);
  const double s22 = -mu / 3 * std::pow(l, -5.0 / 3) * (l * l - 1) + K * (l - 1);
  EXPECT_NEAR(s(0, 0), s11, 1e-14 * s11);
  EXPECT_NEAR(s(1, 1), s22, 1e-14 * std::abs(s22));
  EXPECT_NEAR(s(2, 2), s22, 1e-14 * std::abs(s22));
  EXPECT_NEAR(s(0, 1), 0.0, 1e-15);
}

}  // namespace
}  // namespace ivorybill::fem
