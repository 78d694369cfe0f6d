// The rig a stage after the rig stage works on: the option rig_file (a rig.json, edited or made from a phantom's
// truth) when it is set, else the rig stage's "rig" artifact. The stages that move or model the wing read it
// this one way (wingbeat, patagium).
#pragma once

#include <map>
#include <string>

#include <glm/glm.hpp>

#include "pipeline/stage.h"
#include "rig/rig_model.h"

namespace ivorybill::pipeline::stages {

// The rig stage's second pose (artifact "second_pose", when rig.second_pose is set): the scan it read and the
// joint centres carried into that scan by their parent bones (as second_pose_joints.mrk.json holds them), so that
// a later stage (patagium) models the motion between the poses in the same run.
struct SecondPose {
  std::string scan;                                 // the second scan's path, as rig.second_pose gave it
  std::map<std::string, glm::dvec3> joint_centres;  // mm LPS, by rig joint name
};

// The option spec of rig_file.
OptionSpec rig_file_option();

// InvalidInputError naming the stage when neither is there, the file is not an ivorybill.rig/1 JSON or its rig
// is malformed.
rig::Rig read_rig(StageContext& c, const char* stage);

}  // namespace ivorybill::pipeline::stages
