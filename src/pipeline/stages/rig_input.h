// The rig a stage after the rig stage works on: the option rig_file (a rig.json, edited or made from a phantom's
// truth) when it is set, else the rig stage's "rig" artifact. The stages that move or model the wing read it
// this one way (wingbeat, patagium).
#pragma once

#include "pipeline/stage.h"
#include "rig/rig_model.h"

namespace ivorybill::pipeline::stages {

// The option spec of rig_file.
OptionSpec rig_file_option();

// InvalidInputError naming the stage when neither is there, the file is not an ivorybill.rig/1 JSON or its rig
// is malformed.
rig::Rig read_rig(StageContext& c, const char* stage);

}  // namespace ivorybill::pipeline::stages
