#include "fem/fem_model.h"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::fem {

double signed_volume(const FemModel& m, std::size_t t) {
  const Tet4& e = m.tets[t];
  const glm::dvec3 a = m.nodes[static_cast<std::size_t>(e[0])];
  return glm::dot(
             m.nodes[static_cast<std::size_t>(e[1])] - a,
             glm::cross(m.nodes[static_cast<std::size_t>(e[2])] - a, m.nodes[static_cast<std::size_t>(e[3])] - a)) /
         6.0;
}

void validate(const FemModel& m) {
  const auto n = static_cast<std::int64_t>(m.nodes.size());
  for (std::size_t i = 0; i < m.nodes.size(); ++i)
    if (!std::isfinite(m.nodes[i].x) || !std::isfinite(m.nodes[i].y) || !std::isfinite(m.nodes[i].z))
      throw InvalidInputError(fmt::format("FEM model: node {} is not finite", i));
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    for (std::int32_t v : m.tets[t])
      if (v < 0 || v >= n)
        throw InvalidInputError(fmt::format("FEM model: tetrahedron {} names node {} of {}", t, v, n));
    if (const double vol = signed_volume(m, t); !(vol > 0.0))
      throw InvalidInputError(fmt::format(
          "FEM model: tetrahedron {} has signed volume {:.3g} mm^3; every tetrahedron must be positively oriented", t,
          vol));
  }
  std::set<std::string> materials;
  for (const NeoHookean& mat : m.materials) {
    if (!(mat.c10_mpa > 0.0) || !(mat.d1_per_mpa > 0.0) || !std::isfinite(mat.c10_mpa) ||
        !std::isfinite(mat.d1_per_mpa))
      throw InvalidInputError(fmt::format("FEM model: material {} has C10 {} MPa and D1 {} /MPa; both must be > 0",
                                          mat.name, mat.c10_mpa, mat.d1_per_mpa));
    materials.insert(mat.name);
  }
  std::vector<int> owner(m.tets.size(), 0);
  for (const ElementSet& s : m.element_sets) {
    if (!materials.count(s.material))
      throw InvalidInputError(
          fmt::format("FEM model: element set {} names material '{}', which is not defined", s.name, s.material));
    for (std::int32_t e : s.elements) {
      if (e < 0 || static_cast<std::size_t>(e) >= m.tets.size())
        throw InvalidInputError(
            fmt::format("FEM model: element set {} names element {} of {}", s.name, e, m.tets.size()));
      ++owner[static_cast<std::size_t>(e)];
    }
  }
  for (std::size_t t = 0; t < owner.size(); ++t)
    if (owner[t] != 1)
      throw InvalidInputError(
          fmt::format("FEM model: tetrahedron {} is in {} element sets; each must be in exactly one", t, owner[t]));
  std::map<std::string, std::size_t> node_sets;
  for (const NodeSet& s : m.node_sets) {
    for (std::int32_t v : s.nodes)
      if (v < 0 || v >= n)
        throw InvalidInputError(fmt::format("FEM model: node set {} names node {} of {}", s.name, v, n));
    node_sets[s.name] = s.nodes.size();
  }
  for (const auto& [set, mask] : m.prescribed_components)
    if (!node_sets.count(set))
      throw InvalidInputError(
          fmt::format("FEM model: prescribed_components names node set '{}', which is not defined", set));
  for (const LoadStep& step : m.steps)
    for (const auto& [set, d] : step.displacement_mm) {
      const auto it = node_sets.find(set);
      if (it == node_sets.end())
        throw InvalidInputError(
            fmt::format("FEM model: step {} moves node set '{}', which is not defined", step.name, set));
      if (d.size() != it->second)
        throw InvalidInputError(fmt::format("FEM model: step {} gives {} displacements for node set {} of {} nodes",
                                            step.name, d.size(), set, it->second));
      for (const glm::dvec3& u : d)
        if (!std::isfinite(u.x) || !std::isfinite(u.y) || !std::isfinite(u.z))
          throw InvalidInputError(
              fmt::format("FEM model: step {} has a non-finite displacement in node set {}", step.name, set));
    }
}

}  // namespace ivorybill::fem
