#include "fem/element_fields.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "core/error.h"
#include "fem/neo_hookean_law.h"
#include "fem/tet4_kinematics.h"

namespace ivorybill::fem {

std::vector<ElementField> element_fields(const FemModel& m, const std::vector<glm::dvec3>& u) {
  if (u.size() != m.nodes.size())
    throw InvalidInputError("element fields: " + std::to_string(u.size()) + " displacements for " +
                            std::to_string(m.nodes.size()) + " nodes");
  const std::vector<Tet4Reference> refs = tet4_references(m);
  const std::vector<const NeoHookean*> material = element_materials(m);
  std::vector<ElementField> out(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const Eigen::Matrix3d F = deformation_gradient(refs[t], m.tets[t], u);
    const Eigen::Matrix3d C = F.transpose() * F;
    ElementField& f = out[t];
    f.volume_ratio = F.determinant();
    f.green_lagrange_strain = 0.5 * (C - Eigen::Matrix3d::Identity());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C, Eigen::EigenvaluesOnly);
    f.principal_stretch = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    if (!(f.volume_ratio > 0.0)) continue;  // an inverted element has no stress in this law; J says so
    const Eigen::Matrix3d s = neo_hookean_cauchy(*material[t], F);
    f.cauchy_stress_mpa = s;
    const Eigen::Matrix3d dev = s - s.trace() / 3.0 * Eigen::Matrix3d::Identity();
    f.von_mises_mpa = std::sqrt(1.5 * dev.squaredNorm());
  }
  return out;
}

std::vector<double> node_means(const FemModel& m, const std::vector<double>& per_tet, double unused) {
  if (per_tet.size() != m.tets.size())
    throw InvalidInputError("node means: " + std::to_string(per_tet.size()) + " values for " +
                            std::to_string(m.tets.size()) + " tetrahedra");
  std::vector<double> sum(m.nodes.size(), 0.0), count(m.nodes.size(), 0.0);
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (std::int32_t n : m.tets[t]) {
      sum[static_cast<std::size_t>(n)] += per_tet[t];
      count[static_cast<std::size_t>(n)] += 1.0;
    }
  for (std::size_t n = 0; n < sum.size(); ++n) sum[n] = count[n] > 0.0 ? sum[n] / count[n] : unused;
  return sum;
}

}  // namespace ivorybill::fem
