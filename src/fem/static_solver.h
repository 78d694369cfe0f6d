// The built-in quasi-static, large-deformation solver of a FemModel: the displacement field that minimises
// the neo-Hookean strain energy (the law of CalculiX's NEO HOOKE, fem/neo_hookean_law.h) of linear
// tetrahedra with one integration point (ccx's C3D4) under each load step's prescribed node displacements.
// Each step is ramped linearly in increments, as ccx ramps *BOUNDARY values over a step; each increment is
// solved by Newton's method with the exact tangent, a backtracking line search on the energy that never
// accepts an inverted element, and Eigen's sparse LDL^T factorisation. An increment that does not converge
// is cut back (halved) down to a smallest increment, as ccx's automatic incrementation does.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/progress.h"
#include "fem/fem_model.h"

namespace ivorybill::fem {

struct StaticSolverOptions {
  // Increments as fractions of a step (each step's period is 1), as ccx's *STATIC line.
  double initial_increment = 0.1;
  double min_increment = 1e-4;
  double max_increment = 0.25;
  // Newton iterations allowed before an increment is cut back.
  int max_iterations = 20;
  // Convergence: the largest residual force at a free component / the largest reaction force (ccx's R_n
  // compares with the average force instead), and the largest Newton correction / the largest displacement
  // change of the increment (ccx's C_n). Both must hold. The defaults are the CalculiX export's (calculix_deck.h),
  // so that both programs stop alike; Newton's quadratic convergence usually lands far below them.
  double residual_tolerance = 1e-6;
  double correction_tolerance = 1e-6;
  // Wall-clock limit of the whole solve in seconds (0: none); passing it is a SolverError.
  double time_limit_s = 0.0;
};

struct StaticStepResult {
  std::string name;
  std::vector<glm::dvec3> displacement_mm;   // per node, at the step's end
  std::vector<glm::dvec3> reaction_force_n;  // per node: the internal force at prescribed components, 0 at free ones
  int increments = 0;
  int iterations = 0;           // Newton iterations over the step's increments
  double residual_ratio = 0.0;  // the converged residual measure of the last increment
  int shifted_iterations = 0;   // Newton iterations whose tangent needed a shift (not positive definite)
  double seconds = 0.0;         // since the solve began, at the step's end
};

struct StaticSolution {
  std::vector<StaticStepResult> steps;
  double seconds = 0.0;
};

// Validates the model (fem::validate) and the options (ConfigError naming the field). Throws
// InvalidInputError when two node sets prescribe different values to one node's component in a step, and
// SolverError when an increment cannot be solved (the step, the increment, the residual and what to try),
// when the tangent is singular (a part of the model no prescribed node holds) or the time limit passes.
StaticSolution solve_static(const FemModel& model, const StaticSolverOptions& options = {},
                            const ProgressCallback& progress = {});

}  // namespace ivorybill::fem
