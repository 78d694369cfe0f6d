#include "fem/tet4_kinematics.h"

#include <map>

#include <Eigen/LU>

namespace ivorybill::fem {

std::vector<Tet4Reference> tet4_references(const FemModel& m) {
  std::vector<Tet4Reference> out(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const Tet4& e = m.tets[t];
    const glm::dvec3 x0 = m.nodes[static_cast<std::size_t>(e[0])];
    Eigen::Matrix3d edges;  // columns X_a - X_0, a = 1..3
    for (int a = 1; a < 4; ++a) {
      const glm::dvec3 d = m.nodes[static_cast<std::size_t>(e[static_cast<std::size_t>(a)])] - x0;
      edges.col(a - 1) << d.x, d.y, d.z;
    }
    // F = [x_a - x_0] edges^-1, so grad N_a is row a-1 of edges^-1 and grad N_0 minus their sum.
    const Eigen::Matrix3d inverse = edges.inverse();
    out[t].shape_gradient.bottomRows<3>() = inverse;
    out[t].shape_gradient.row(0) = -inverse.colwise().sum();
    out[t].volume = edges.determinant() / 6.0;
  }
  return out;
}

Eigen::Matrix3d deformation_gradient(const Tet4Reference& r, const Tet4& tet, const std::vector<glm::dvec3>& u) {
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  for (int a = 0; a < 4; ++a) {
    const glm::dvec3& ua = u[static_cast<std::size_t>(tet[static_cast<std::size_t>(a)])];
    F += Eigen::Vector3d(ua.x, ua.y, ua.z) * r.shape_gradient.row(a);
  }
  return F;
}

std::vector<const NeoHookean*> element_materials(const FemModel& m) {
  std::map<std::string, const NeoHookean*> by_name;
  for (const NeoHookean& mat : m.materials) by_name[mat.name] = &mat;
  std::vector<const NeoHookean*> out(m.tets.size(), nullptr);
  for (const ElementSet& s : m.element_sets)
    for (std::int32_t e : s.elements) out[static_cast<std::size_t>(e)] = by_name.at(s.material);
  return out;
}

}  // namespace ivorybill::fem
