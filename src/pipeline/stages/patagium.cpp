// Stage "patagium": per wing, the skin fold between shoulder, elbow and wrist found in the CT from the rig's
// joint centres (fem/patagium_voxels.h), its slab (fem/membrane_sheet.h) meshed by TetGen with the mid-surface
// inside, and its FEM model (fem/patagium_model.h) written for CalculiX, Gmsh, FEBio and ParaView. With the
// joint centres of a second pose (the rig stage's second_pose_joints.mrk.json, or any markups naming
// <side>_shoulder, <side>_elbow, <side>_wrist), the model's load carries the attachments there and the built-in
// solver solves it; the solved membrane goes to <side>_solved.vtu with its displacements, principal stretch and
// von Mises stress per node (the mean of its tetrahedra's).
//   patagium/<side>_membrane.vtp   the slab's surface
//   patagium/<side>.inp, .msh, .feb, <side>_mesh.vtu
//   patagium/<side>_solved.vtu     (with a second pose)
#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "fem/calculix_deck.h"
#include "fem/element_fields.h"
#include "fem/febio_feb.h"
#include "fem/gmsh_msh.h"
#include "fem/membrane_sheet.h"
#include "fem/patagium_model.h"
#include "fem/patagium_voxels.h"
#include "fem/static_solver.h"
#include "fem/tet_meshing.h"
#include "io/mesh_writer.h"
#include "io/slicer_markups.h"
#include "io/vtu_writer.h"
#include "pipeline/stages/rig_input.h"
#include "pipeline/stages/stages.h"
#include "rig/rig_model.h"

namespace ivorybill::pipeline::stages {

namespace {

const char* const kStage = "patagium";

// The rig's centres of one wing; the hand's end is the major digit's joint.
fem::WingJointCentres rig_wing(const rig::Rig& rig, const std::string& side) {
  const auto centre = [&](const std::string& joint) {
    if (rig.index(side + "_" + joint) < 0)
      throw InvalidInputError(
          fmt::format("patagium: the rig has no {}_{} joint; the {} wing's patagium needs the "
                      "shoulder, elbow, wrist and major digit",
                      side, joint, side));
    return rig.joint(side + "_" + joint).centre;
  };
  return {centre("shoulder"), centre("elbow"), centre("wrist"), centre("major_digit")};
}

// The second pose's centres of one wing from markups; without the digit, the hand is taken straight on from the
// forearm, as long as in the first pose.
fem::WingJointCentres markup_wing(const std::vector<io::MarkupPoint>& points, const std::string& file,
                                  const std::string& side, const fem::WingJointCentres& rest) {
  std::map<std::string, glm::dvec3> at;
  for (const io::MarkupPoint& p : points) at[p.label] = p.position;
  const auto centre = [&](const std::string& joint) {
    const auto it = at.find(side + "_" + joint);
    if (it == at.end())
      throw InvalidInputError(
          fmt::format("patagium.second_pose_joints: {} has no point labelled {}_{}", file, side, joint));
    return it->second;
  };
  fem::WingJointCentres w{centre("shoulder"), centre("elbow"), centre("wrist"), {}};
  const auto digit = at.find(side + "_major_digit");
  w.digit = digit != at.end() ? digit->second
                              : w.wrist + glm::length(rest.digit - rest.wrist) * glm::normalize(w.wrist - w.elbow);
  return w;
}

io::TetGrid tet_grid(const fem::FemModel& m) {
  io::TetGrid g;
  g.points = m.nodes;
  g.tets.assign(m.tets.begin(), m.tets.end());
  io::VtuIntCellArray region{"element_set", std::vector<std::int32_t>(m.tets.size(), -1)};
  for (std::size_t s = 0; s < m.element_sets.size(); ++s)
    for (std::int32_t e : m.element_sets[s].elements) region.values[static_cast<std::size_t>(e)] = static_cast<int>(s);
  g.cell_arrays.push_back(std::move(region));
  return g;
}

nlohmann::json wing_patagium(StageContext& c, const std::string& side, const fem::WingJointCentres& rest,
                             const fem::WingJointCentres* moved) {
  const Volume& hu = c.artifacts.get<Volume>("volume");
  const LabelMap& skin = c.artifacts.get<LabelMap>("skin_mask");
  const LabelMap& bone = c.artifacts.get<LabelMap>("bone_mask");
  fem::PatagiumVoxelOptions vo;
  vo.max_thickness_mm = c.options.number("max_thickness_mm");
  const fem::PatagiumVoxels voxels = fem::patagium_voxels(hu, skin, bone, side, rest.shoulder, rest.elbow, rest.wrist,
                                                          vo, sub_progress(c.progress, 0.0, 0.3));
  nlohmann::json out;
  out["voxels"] = voxels.to_json();
  fem::MembraneSheetOptions so;
  so.thickness_mm = c.options.has("thickness_mm") ? c.options.number("thickness_mm") : voxels.median_thickness_mm;
  so.edge_mm = c.options.number("edge_thicknesses") * so.thickness_mm;
  so.cell_mm = std::min({hu.geometry.spacing.x, hu.geometry.spacing.y, hu.geometry.spacing.z});
  so.edge_mm = std::max(so.edge_mm, so.cell_mm);
  const fem::MembraneSheet sheet =
      fem::membrane_sheet(voxels.centres_mm, glm::cross(rest.elbow - rest.shoulder, rest.wrist - rest.shoulder), so);
  out["thickness_mm"] = so.thickness_mm;
  out["thickness_source"] = c.options.has("thickness_mm") ? "configured" : "measured (median)";
  out["edge_mm"] = so.edge_mm;
  out["mid_surface_area_mm2"] = sheet.area_mm2;
  out["mid_surface_smoothing_iterations"] = sheet.smoothing_iterations;
  io::write_mesh(c.run_dir.output_path("patagium/" + side + "_membrane.vtp"), sheet.surface, io::MeshFormat::vtp);
  c.run_dir.record_output("patagium/" + side + "_membrane.vtp");

  fem::TetMeshOptions mo;
  mo.max_radius_edge = c.options.number("max_radius_edge");
  mo.min_dihedral_deg = c.options.number("min_dihedral_deg");
  const fem::TetMeshResult mesh = fem::tetrahedralize_surface(sheet.surface, {}, mo, sheet.interior_triangles);
  out["mesh"] = mesh.quality.to_json();
  out["mesh"]["switches"] = mesh.switches;
  report_progress(c.progress, "patagium", 0.4);

  fem::PatagiumModelOptions po;
  po.max_step_deg = c.options.number("max_step_deg");
  const fem::PatagiumModel pm = fem::patagium_model(mesh.model, rest, moved ? *moved : rest, po);
  fem::FemModel model = pm.model;
  if (!moved) model.steps.clear();  // no second pose: the model without a load
  out["model"] = pm.to_json();
  const std::string base = "patagium/" + side;
  c.run_dir.write_output(base + ".inp", fem::calculix_deck(model));
  c.run_dir.write_output(base + ".msh", fem::write_gmsh_msh41(model));
  c.run_dir.write_output(base + ".feb", fem::write_febio_feb(model));
  io::write_vtu(c.run_dir.output_path(base + "_mesh.vtu"), tet_grid(model));
  c.run_dir.record_output(base + "_mesh.vtu");
  if (!moved) return out;

  fem::StaticSolverOptions solver;
  solver.time_limit_s = c.options.number("time_limit_s");
  const fem::StaticSolution solution = fem::solve_static(model, solver, sub_progress(c.progress, 0.45, 0.95));
  const fem::StaticStepResult& end = solution.steps.back();
  const std::vector<fem::ElementField> fields = fem::element_fields(model, end.displacement_mm);
  // Per node, the mean over its tetrahedra (the VTU holds point arrays).
  std::vector<double> stretch(model.nodes.size(), 0.0), mises(model.nodes.size(), 0.0), count(model.nodes.size(), 0.0);
  double max_stretch = 0.0, max_mises = 0.0;
  for (std::size_t t = 0; t < model.tets.size(); ++t) {
    max_stretch = std::max(max_stretch, fields[t].principal_stretch[2]);
    max_mises = std::max(max_mises, fields[t].von_mises_mpa);
    for (std::int32_t n : model.tets[t]) {
      stretch[static_cast<std::size_t>(n)] += fields[t].principal_stretch[2];
      mises[static_cast<std::size_t>(n)] += fields[t].von_mises_mpa;
      count[static_cast<std::size_t>(n)] += 1.0;
    }
  }
  io::TetGrid solved = tet_grid(model);
  io::VtuPointArray u{"displacement_mm", 3, {}}, s{"max_principal_stretch", 1, {}}, v{"von_mises_mpa", 1, {}};
  for (std::size_t n = 0; n < model.nodes.size(); ++n) {
    for (int k = 0; k < 3; ++k) u.values.push_back(end.displacement_mm[n][k]);
    s.values.push_back(count[n] > 0 ? stretch[n] / count[n] : 1.0);
    v.values.push_back(count[n] > 0 ? mises[n] / count[n] : 0.0);
  }
  solved.point_arrays = {u, s, v};
  io::write_vtu(c.run_dir.output_path(base + "_solved.vtu"), solved);
  c.run_dir.record_output(base + "_solved.vtu");
  int increments = 0, iterations = 0, shifted = 0;
  for (const fem::StaticStepResult& step : solution.steps) {
    increments += step.increments;
    iterations += step.iterations;
    shifted += step.shifted_iterations;
  }
  const auto chord = [&](bool solved_pose) {
    const auto at = [&](std::int32_t n) {
      return model.nodes[static_cast<std::size_t>(n)] +
             (solved_pose ? end.displacement_mm[static_cast<std::size_t>(n)] : glm::dvec3(0.0));
    };
    return glm::length(at(pm.chord_end) - at(pm.chord_start));
  };
  out["solve"] = {{"steps", solution.steps.size()},
                  {"increments", increments},
                  {"iterations", iterations},
                  {"shifted_tangent_iterations", shifted},
                  {"seconds", solution.seconds},
                  {"max_principal_stretch", max_stretch},
                  {"max_von_mises_mpa", max_mises},
                  {"ligament_chord_mm", {{"first_pose", chord(false)}, {"second_pose", chord(true)}}},
                  {"shoulder_wrist_mm",
                   {{"first_pose", glm::length(rest.wrist - rest.shoulder)},
                    {"second_pose", glm::length(moved->wrist - moved->shoulder)}}}};
  return out;
}

}  // namespace

StageDefinition patagium_stage() {
  StageDefinition s;
  s.name = kStage;
  s.version = 1;
  s.summary =
      "the patagium of each wing from the CT and the rig: its voxels, a slab meshed by TetGen, the FEM model "
      "(attachments, ligament, neo-Hookean materials) -> patagium/<side>.inp, .msh, .feb, _mesh.vtu; with a "
      "second pose's joint centres, solved -> _solved.vtu";
  s.consumes = {"volume", "skin_mask", "bone_mask"};
  s.optional_consumes = {"rig"};
  const fem::PatagiumVoxelOptions vo;
  const fem::TetMeshOptions mo;
  const fem::PatagiumModelOptions po;
  s.options = {
      rig_file_option(),
      choice_option("sides", "both", {"both", "left", "right"}, "the wings whose patagium is modelled"),
      number_option("max_thickness_mm", vo.max_thickness_mm, 0.1, 50.0, "mm",
                    "thinner than this across the joint triangle's plane is the fold (the arm's flesh is thicker)"),
      optional_number_option("thickness_mm", 0.05, 20.0, "mm",
                             "the slab's thickness; empty: the fold's measured median partial-volume thickness"),
      number_option("edge_thicknesses", 1.5, 1.0, 2.0, "",
                    "the mid-surface's triangle edge in thicknesses (1-2: the mesh's size against its layers)"),
      number_option("max_radius_edge", 2.0, 1.0, 10.0, "", "TetGen's radius-edge bound (-q)"),
      number_option("min_dihedral_deg", mo.min_dihedral_deg, 0.0, 60.0, "deg",
                    "TetGen's minimum dihedral target (best effort)"),
      number_option("max_step_deg", po.max_step_deg, 1.0, 90.0, "deg", "the largest bone rotation of one load step"),
      input_path_option("second_pose_joints",
                        "markups (.mrk.json or .fcsv) of the joint centres in the second pose, e.g. the rig stage's "
                        "second_pose_joints.mrk.json; empty: the model is written without a load and not solved"),
      number_option("time_limit_s", 1800.0, 1.0, 1e6, "s", "the solve's time limit per wing"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{1ull << 30, 0}; };
  s.run = [](StageContext& c) {
    const rig::Rig rig = read_rig(c, kStage);
    const std::string sides = c.options.text("sides");
    const std::string second_file = c.options.text("second_pose_joints");
    const std::vector<io::MarkupPoint> second =
        second_file.empty() ? std::vector<io::MarkupPoint>{} : io::read_slicer_markups(second_file);
    std::vector<std::string> failures;
    int modelled = 0;
    for (const std::string side : {"l", "r"}) {
      if ((side == "l" && sides == "right") || (side == "r" && sides == "left")) continue;
      const fem::WingJointCentres rest = rig_wing(rig, side);
      fem::WingJointCentres moved;
      if (!second_file.empty()) moved = markup_wing(second, second_file, side, rest);
      try {
        c.metrics[side] = wing_patagium(c, side, rest, second_file.empty() ? nullptr : &moved);
        ++modelled;
      } catch (const InvalidInputError& e) {
        // One wing without a patagium (a damaged or folded wing) does not stop the other.
        c.warnings.push_back(fmt::format("{} wing: {}", side, e.what()));
        c.metrics[side] = {{"error", e.what()}};
        failures.push_back(fmt::format("{} wing: {}", side, e.what()));
      }
    }
    if (modelled == 0)
      throw InvalidInputError(fmt::format("patagium: no wing could be modelled: {}", fmt::join(failures, "; ")));
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
