// The patagium's report pictures (report/). From the patagium stage: the mesh's quality (histograms of the
// radius-edge ratio and of the dihedral angles, the bounds asked shaded) and the attachments (the membrane's
// nodes coloured by node set). From patagium_fem: the membrane coloured by its largest principal stretch and by
// von Mises stress, each drawn on the first pose's shape and on the solved one, and the ligament's chord over the
// load steps against the rig's shoulder-wrist distance. Each returns the images' entries for c.metrics["images"];
// without a display the surface pictures are skipped with a warning, the charts are still drawn.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "fem/element_fields.h"
#include "fem/static_solver.h"
#include "fem/tet_meshing.h"
#include "pipeline/stage.h"
#include "pipeline/stages/patagium_models.h"

namespace ivorybill::pipeline::stages {

nlohmann::json write_patagium_mesh_pictures(StageContext& c, const WingPatagium& wing,
                                            const fem::TetMeshQuality& quality, const fem::TetMeshOptions& bounds);

// fields: element_fields of the last step's displacements; chord_mm: the ligament's chord at the first pose and
// at each step's end.
nlohmann::json write_patagium_solution_pictures(StageContext& c, const WingPatagium& wing,
                                                const fem::StaticSolution& solution,
                                                const std::vector<fem::ElementField>& fields,
                                                const std::vector<double>& chord_mm);

}  // namespace ivorybill::pipeline::stages
