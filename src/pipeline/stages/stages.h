// The definitions of the built-in stages, one file each.
#pragma once

#include "pipeline/stage.h"

namespace ivorybill::pipeline::stages {

StageDefinition load_stage();           // input file/folder -> "volume" (HU)
StageDefinition hu_statistics_stage();  // "volume" -> HU histogram and statistics

}  // namespace ivorybill::pipeline::stages
