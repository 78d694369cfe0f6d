// Stage "patagium_fem": each wing's patagium model from the patagium stage solved by the built-in quasi-static
// neo-Hookean solver (fem/static_solver.h) through its load steps into the second pose, its element fields
// (principal stretches, von Mises stress, volume ratio), the ligament's chord over the steps and, when the
// patagium stage found the second scan's fold, the solved membrane's distance to it beside the distance of the
// membrane carried by one rigid motion.
//   patagium/<side>_solved.vtu        the last step: displacements per node, fields per tetrahedron (and their
//                                     node means, for smooth colouring)
//   patagium/<side>_steps.pvd         every step's end as a ParaView time series (time = step number)
//   report/patagium_<side>_stretch_*.png, _von_mises_*.png, _chord.png
#include <algorithm>

#include <fmt/format.h>

#include "core/error.h"
#include "fem/element_fields.h"
#include "fem/pose_prediction.h"
#include "fem/static_solver.h"
#include "io/pvd_collection.h"
#include "io/vtu_writer.h"
#include "pipeline/stages/patagium_models.h"
#include "pipeline/stages/patagium_report.h"
#include "pipeline/stages/stages.h"

namespace ivorybill::pipeline::stages {
namespace {

// The model's mesh with a step's displacements and its element fields.
io::TetGrid solved_grid(const fem::FemModel& m, const std::vector<glm::dvec3>& u,
                        const std::vector<fem::ElementField>& fields) {
  io::TetGrid g = model_grid(m);
  io::VtuCellArray stretch{"max_principal_stretch", 1, {}}, mises{"von_mises_mpa", 1, {}}, j{"volume_ratio", 1, {}};
  for (const fem::ElementField& f : fields) {
    stretch.values.push_back(f.principal_stretch[2]);
    mises.values.push_back(f.von_mises_mpa);
    j.values.push_back(f.volume_ratio);
  }
  io::VtuPointArray disp{"displacement_mm", 3, {}};
  for (const glm::dvec3& d : u) disp.values.insert(disp.values.end(), {d.x, d.y, d.z});
  g.point_arrays = {disp,
                    {"max_principal_stretch_node_mean", 1, fem::node_means(m, stretch.values, 1.0)},
                    {"von_mises_mpa_node_mean", 1, fem::node_means(m, mises.values)}};
  g.cell_value_arrays = {std::move(stretch), std::move(mises), std::move(j)};
  return g;
}

double chord(const WingPatagium& w, const std::vector<glm::dvec3>* u) {
  const auto at = [&](std::int32_t n) {
    const auto i = static_cast<std::size_t>(n);
    return w.model.model.nodes[i] + (u ? (*u)[i] : glm::dvec3(0.0));
  };
  return glm::length(at(w.model.chord_end) - at(w.model.chord_start));
}

// The fields' extremes over the tetrahedra.
struct FieldExtremes {
  double max_stretch = 1.0, max_mises = 0.0, min_volume_ratio = 1e300;
};
FieldExtremes extremes_of(const std::vector<fem::ElementField>& fields) {
  FieldExtremes e;
  for (const fem::ElementField& f : fields) {
    e.max_stretch = std::max(e.max_stretch, f.principal_stretch[2]);
    e.max_mises = std::max(e.max_mises, f.von_mises_mpa);
    e.min_volume_ratio = std::min(e.min_volume_ratio, f.volume_ratio);
  }
  return e;
}

nlohmann::json solve_wing(StageContext& c, const WingPatagium& wing, const ProgressCallback& progress,
                          nlohmann::json& images) {
  const fem::FemModel& model = wing.model.model;
  fem::StaticSolverOptions options;
  options.time_limit_s = c.options.number("time_limit_s");
  const fem::StaticSolution solution = fem::solve_static(model, options, progress);
  const std::string base = "patagium/" + wing.side;
  std::vector<io::PvdEntry> series;
  std::vector<double> chord_mm{chord(wing, nullptr)};
  std::vector<fem::ElementField> fields;
  io::TetGrid grid;
  FieldExtremes end_extremes;
  nlohmann::json steps = nlohmann::json::array();
  for (std::size_t k = 0; k < solution.steps.size(); ++k) {
    const fem::StaticStepResult& step = solution.steps[k];
    fields = fem::element_fields(model, step.displacement_mm);
    grid = solved_grid(model, step.displacement_mm, fields);
    const std::string file = fmt::format("{}_step_{}.vtu", base, k + 1);
    io::write_vtu(c.run_dir.output_path(file), grid);
    c.run_dir.record_output(file);
    series.push_back({static_cast<double>(k + 1), 0, fmt::format("{}_step_{}.vtu", wing.side, k + 1)});
    chord_mm.push_back(chord(wing, &step.displacement_mm));
    end_extremes = extremes_of(fields);
    steps.push_back({{"name", step.name},
                     {"increments", step.increments},
                     {"iterations", step.iterations},
                     {"shifted_tangent_iterations", step.shifted_iterations},
                     {"residual_ratio", step.residual_ratio},
                     {"seconds", step.seconds},
                     {"ligament_chord_mm", chord_mm.back()},
                     {"max_principal_stretch", end_extremes.max_stretch}});
  }
  io::write_pvd(c.run_dir.output_path(base + "_steps.pvd"), series);
  c.run_dir.record_output(base + "_steps.pvd");
  const fem::StaticStepResult& end = solution.steps.back();
  io::write_vtu(c.run_dir.output_path(base + "_solved.vtu"), grid);  // the last step's, under its own name
  c.run_dir.record_output(base + "_solved.vtu");
  const double shoulder_wrist_0 = glm::length(wing.rest.wrist - wing.rest.shoulder),
               shoulder_wrist_1 = glm::length(wing.moved->wrist - wing.moved->shoulder);
  nlohmann::json out = {
      {"steps", steps},
      {"seconds", solution.seconds},
      {"max_principal_stretch", end_extremes.max_stretch},
      {"max_von_mises_mpa", end_extremes.max_mises},
      {"min_volume_ratio", end_extremes.min_volume_ratio},
      {"ligament_chord_mm", {{"first_pose", chord_mm.front()}, {"second_pose", chord_mm.back()}}},
      {"shoulder_wrist_mm", {{"first_pose", shoulder_wrist_0}, {"second_pose", shoulder_wrist_1}}},
      // Lengthening compares like with like: the ligament runs insertion to insertion, short of the joints.
      {"chord_lengthening_points_of_rig",
       100.0 * ((chord_mm.back() - chord_mm.front()) - (shoulder_wrist_1 - shoulder_wrist_0)) / shoulder_wrist_0}};
  if (!wing.second_pose_fold_mm.empty()) {
    std::vector<glm::dvec3> solved = model.nodes;
    for (std::size_t n = 0; n < solved.size(); ++n) solved[n] += end.displacement_mm[n];
    const fem::DistanceSummary s = fem::summarise_distances(fem::nearest_distances(solved, wing.second_pose_fold_mm));
    const fem::DistanceSummary r = fem::summarise_distances(
        fem::nearest_distances(fem::rigidly_carried_nodes(model, model.steps.back()), wing.second_pose_fold_mm));
    out["to_second_scan_fold"] = {{"solved", s.to_json()},
                                  {"rigidly_carried", r.to_json()},
                                  {"fold_voxels", wing.second_pose_fold_mm.size()},
                                  {"solved_closer", s.mean_mm < r.mean_mm}};
  }
  for (auto& image : write_patagium_solution_pictures(c, wing, solution, fields, chord_mm)) images.push_back(image);
  return out;
}

}  // namespace

StageDefinition patagium_fem_stage() {
  StageDefinition s;
  s.name = "patagium_fem";
  s.version = 1;
  s.summary =
      "each wing's patagium model solved into the second pose by the built-in neo-Hookean solver -> "
      "patagium/<side>_solved.vtu, _steps.pvd; stretch, stress and chord pictures; the distance to the second scan's "
      "fold beside a rigid carry's";
  s.consumes = {"patagium_models"};
  s.options = {
      number_option("time_limit_s", 1800.0, 1.0, 1e6, "s", "the solve's time limit per wing"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{2ull << 30, 0}; };
  s.run = [](StageContext& c) {
    const PatagiumModels& wings = c.artifacts.get<PatagiumModels>("patagium_models");
    nlohmann::json images = nlohmann::json::array();
    std::size_t solved = 0, loaded = 0;
    for (const WingPatagium& w : wings) loaded += !w.model.model.steps.empty();
    // Nothing to solve is said, not failed: the models are written, and a first run on one scan completes.
    if (loaded == 0)
      c.warnings.push_back(
          "nothing solved: no wing's model has a load, since the patagium stage had no second pose (set "
          "rig.second_pose to the other pose's scan, patagium.second_pose_joints to its joint centres, or "
          "patagium.wingbeat_phase with the wingbeat stage)");
    for (const WingPatagium& w : wings) {
      if (w.model.model.steps.empty()) continue;
      const double a = static_cast<double>(solved) / static_cast<double>(loaded);
      c.metrics[w.side] = solve_wing(c, w, sub_progress(c.progress, a, a + 1.0 / static_cast<double>(loaded)), images);
      ++solved;
    }
    c.metrics["solved_wings"] = solved;
    c.metrics["images"] = images;
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
