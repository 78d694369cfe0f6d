// The CalculiX input deck (.inp) of a FemModel: nodes, C3D4 elements per element set, node sets, neo-Hookean
// materials and solid sections, then one nonlinear static step per LoadStep whose moved node sets get
// nonzero *BOUNDARY values (ccx ramps them over the step) and whose nodal displacements and reaction forces
// are printed to job.dat for every node (parse_calculix_dat reads them back). Keywords follow the CalculiX
// User's Manual, version 2.20 (G. Dhondt), section 7 ("Input deck format"). Units: mm, N, MPa.
#pragma once

#include <array>
#include <map>
#include <string>

#include "fem/fem_model.h"

namespace ivorybill::fem {

struct CalculixOptions {
  std::string heading = "ivorybill FEM model";  // the *HEADING line (one line; no newline)
  // *STEP, INC=: the most increments ccx may take per step before it gives up.
  int max_increments = 1000;
  // *STATIC: the first, smallest and largest increment as fractions of the step's period (which is 1).
  double initial_increment = 0.1;
  double min_increment = 1e-6;
  double max_increment = 0.25;
  // *CONTROLS, PARAMETERS=FIELD: R_n (largest residual force / average force) and C_n (largest correction
  // / largest incremental displacement) at which an iteration counts as converged. The manual's defaults are
  // 0.005 and 0.01; the export's are tight so that ccx's answer can be compared with an analytic one.
  double residual_ratio = 1e-6;
  double correction_ratio = 1e-6;
};

// Validates the model (fem::validate) and the options (ConfigError naming the field), and rejects names
// CalculiX cannot read (empty, longer than 80 characters, with a comma, '*', '=' or a space; two names equal
// up to case, since ccx upper-cases them; a node set called NALL, which the deck defines itself):
// InvalidInputError naming the set.
std::string calculix_deck(const FemModel& model, const CalculixOptions& options = {});

}  // namespace ivorybill::fem
