// What the patagium stage hands to patagium_fem (artifact "patagium_models"): per modelled wing its FEM model,
// the joint centres of both poses and, when a second scan was read, the fold that scan shows, which the solved
// membrane is compared with.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "fem/patagium_model.h"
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

}  // namespace ivorybill::pipeline::stages
