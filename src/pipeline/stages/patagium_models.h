// What the patagium stage hands to patagium_fem (artifact "patagium_models"): per modelled wing its FEM model,
// the joint centres of both poses and, when a second scan was read, the fold that scan shows, which the solved
// membrane is compared with.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "fem/patagium_model.h"
#include "io/vtu_writer.h"
#include "rig/rig_model.h"

namespace ivorybill::pipeline::stages {

struct WingPatagium {
  std::string side;                             // "l" or "r"
  fem::PatagiumModel model;                     // with its load steps when there is a second pose
  fem::WingJointCentres rest;                   // the first pose's (the mesh's)
  std::optional<fem::WingJointCentres> moved;   // the second pose's
  std::vector<glm::dvec3> second_pose_fold_mm;  // the second scan's fold voxel centres; empty without that scan
  rig::SpecimenAxes axes;                       // the rig's, for the pictures' views
};

using PatagiumModels = std::vector<WingPatagium>;

// A model's mesh as a VTU grid: its tetrahedra with the index of their element set ("element_set", -1 for none).
inline io::TetGrid model_grid(const fem::FemModel& m) {
  io::TetGrid g;
  g.points = m.nodes;
  g.tets.assign(m.tets.begin(), m.tets.end());
  io::VtuIntCellArray region{"element_set", std::vector<std::int32_t>(m.tets.size(), -1)};
  for (std::size_t s = 0; s < m.element_sets.size(); ++s)
    for (std::int32_t e : m.element_sets[s].elements)
      region.values[static_cast<std::size_t>(e)] = static_cast<std::int32_t>(s);
  g.cell_arrays.push_back(std::move(region));
  return g;
}

}  // namespace ivorybill::pipeline::stages
