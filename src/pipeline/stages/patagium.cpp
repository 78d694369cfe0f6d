// Stage "patagium": per wing, the skin fold between shoulder, elbow and wrist found in the CT from the rig's
// joint centres (fem/patagium_voxels.h), its slab (fem/membrane_sheet.h) meshed by TetGen with the mid-surface
// inside, and its FEM model (fem/patagium_model.h) written for CalculiX, Gmsh, FEBio and ParaView. With a second
// pose -- the rig stage's (rig.second_pose), joint centres from markups naming <side>_shoulder, <side>_elbow,
// <side>_wrist, or the wingbeat's pose at a phase of its cycle -- the model carries the load that moves the
// attachments there, and with a second scan its fold is found too, for patagium_fem to compare the solved
// membrane with.
//   patagium/<side>_membrane.vtp          the slab's surface
//   patagium/<side>.inp, .msh, .feb, <side>_mesh.vtu
//   report/patagium_<side>_mesh_quality.png, report/patagium_<side>_attachments.png
// Artifact "patagium_models" (patagium_models.h) for patagium_fem.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "fem/calculix_deck.h"
#include "fem/febio_feb.h"
#include "fem/gmsh_msh.h"
#include "fem/membrane_sheet.h"
#include "fem/patagium_materials.h"
#include "fem/patagium_model.h"
#include "fem/patagium_voxels.h"
#include "fem/tet_meshing.h"
#include "io/mesh_writer.h"
#include "io/slicer_markups.h"
#include "io/volume_reader.h"
#include "io/vtu_writer.h"
#include "motion/motion_cycle.h"
#include "pipeline/stages/masks.h"
#include "pipeline/stages/patagium_models.h"
#include "pipeline/stages/patagium_report.h"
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

// An orthonormal frame of the forearm: x along it, z normal to the plane of humerus and forearm.
glm::dmat3 forearm_frame(const fem::WingJointCentres& w) {
  const glm::dvec3 x = glm::normalize(w.wrist - w.elbow);
  const glm::dvec3 z = glm::normalize(glm::cross(w.elbow - w.shoulder, x));
  return glm::dmat3(x, glm::cross(z, x), z);
}

// One wing's centres in the second pose, from joint centres by name (`source` says where they came from). Without
// the digit (the rig stage tracks the hand's joint centre only where a second bone beyond it is found), the hand
// keeps the angle to the forearm it has in the first pose: it turns with the forearm.
fem::WingJointCentres second_pose_wing(const std::map<std::string, glm::dvec3>& at, const std::string& source,
                                       const std::string& side, const fem::WingJointCentres& rest) {
  const auto centre = [&](const std::string& joint) {
    const auto it = at.find(side + "_" + joint);
    if (it == at.end())
      throw InvalidInputError(fmt::format("patagium: {} has no point labelled {}_{}", source, side, joint));
    return it->second;
  };
  fem::WingJointCentres w{centre("shoulder"), centre("elbow"), centre("wrist"), {}};
  const auto digit = at.find(side + "_major_digit");
  w.digit = digit != at.end()
                ? digit->second
                : w.wrist + forearm_frame(w) * glm::transpose(forearm_frame(rest)) * (rest.digit - rest.wrist);
  return w;
}

// The second pose: its joint centres and, when its scan is known, the scan's masks, made as the skin_mask and
// bone_mask stages make them with their default options and this run's thresholds.
struct SecondPoseInput {
  std::map<std::string, glm::dvec3> joints;
  std::string joints_source;
  std::optional<Volume> hu;
  LabelMap skin, bone;
};

// The wingbeat's pose at a phase of its cycle (the nearest frame): every joint's centre.
SecondPoseInput wingbeat_pose(StageContext& c, double phase) {
  if (!c.artifacts.has("motion_cycle"))
    throw ConfigError(
        "patagium.wingbeat_phase is set but there is no wingbeat: run the wingbeat stage before patagium (its "
        "motion cycle gives the pose), or leave wingbeat_phase empty");
  const motion::MotionCycle& cycle = c.artifacts.get<motion::MotionCycle>("motion_cycle");
  const std::size_t n = cycle.frame_count();
  if (n == 0) throw InvalidInputError("patagium: the wingbeat's motion cycle has no frames");
  const std::size_t frame = static_cast<std::size_t>(std::lround(phase * static_cast<double>(n))) % n;
  SecondPoseInput in;
  for (std::size_t j = 0; j < cycle.joints.size(); ++j) in.joints[cycle.joints[j].name] = cycle.position(frame, j);
  in.joints_source = fmt::format("the wingbeat at phase {:g} (frame {} of {})", phase, frame, n);
  return in;
}

std::optional<SecondPoseInput> second_pose_input(StageContext& c) {
  if (c.options.has("wingbeat_phase")) return wingbeat_pose(c, c.options.number("wingbeat_phase"));
  const std::string joints_file = c.options.text("second_pose_joints");
  std::string scan = c.options.text("second_pose_scan");
  const SecondPose* rig_pose = c.artifacts.has("second_pose") ? &c.artifacts.get<SecondPose>("second_pose") : nullptr;
  if (joints_file.empty() && !rig_pose) {
    if (!scan.empty())
      throw ConfigError(
          "patagium.second_pose_scan is set but there are no second-pose joint centres: set rig.second_pose (the "
          "rig stage carries its centres into that scan) or patagium.second_pose_joints");
    return std::nullopt;
  }
  SecondPoseInput in;
  if (!joints_file.empty()) {
    for (const io::MarkupPoint& p : io::read_slicer_markups(joints_file)) in.joints[p.label] = p.position;
    in.joints_source = "patagium.second_pose_joints (" + joints_file + ")";
  } else {
    in.joints = rig_pose->joint_centres;
    in.joints_source = "the rig stage's second pose (" + rig_pose->scan + ")";
    if (scan.empty()) scan = rig_pose->scan;
  }
  if (scan.empty()) return in;
  io::ReadResult read = io::read_volume(scan, {}, {});
  for (const auto& w : read.warnings) c.warnings.push_back("second pose scan: " + w);
  const Thresholds& t = c.artifacts.get<Thresholds>("thresholds");
  nlohmann::json ignored;
  MaskSettings skin;
  skin.threshold_hu = t.air_tissue_hu;
  skin.fill_holes = true;
  skin.min_island_mm3 = 50.0;
  skin.artifact = "patagium.second_pose_scan skin mask";
  in.skin = compute_mask(read.volume, skin, nullptr, ignored);
  MaskSettings bone;
  bone.threshold_hu = t.tissue_bone_hu;
  bone.artifact = "patagium.second_pose_scan bone mask";
  in.bone = compute_mask(read.volume, bone, nullptr, ignored);
  in.hu = std::move(read.volume);
  return in;
}

WingPatagium wing_patagium(StageContext& c, const std::string& side, const fem::WingJointCentres& rest,
                           const SecondPoseInput* second, const rig::SpecimenAxes& axes, nlohmann::json& out,
                           nlohmann::json& images) {
  const Volume& hu = c.artifacts.get<Volume>("volume");
  fem::PatagiumVoxelOptions vo;
  vo.max_thickness_mm = c.options.number("max_thickness_mm");
  const fem::PatagiumVoxels voxels =
      fem::patagium_voxels(hu, c.artifacts.get<LabelMap>("skin_mask"), c.artifacts.get<LabelMap>("bone_mask"), side,
                           rest.shoulder, rest.elbow, rest.wrist, vo, sub_progress(c.progress, 0.0, 0.3));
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
  mo.time_limit_s = c.options.number("tetgen_time_limit_s");
  const fem::TetMeshResult mesh = fem::tetrahedralize_surface(sheet.surface, {}, mo, sheet.interior_triangles);
  out["mesh"] = mesh.quality.to_json();
  out["mesh"]["switches"] = mesh.switches;
  report_progress(c.progress, "patagium", 0.4);

  WingPatagium wing;
  wing.side = side;
  wing.rest = rest;
  wing.axes = axes;
  if (second) wing.moved = second_pose_wing(second->joints, second->joints_source, side, rest);
  fem::PatagiumModelOptions po;
  po.max_step_deg = c.options.number("max_step_deg");
  if (const std::string file = c.options.text("materials"); !file.empty())
    po.materials = fem::read_patagium_materials(file);
  wing.model = fem::patagium_model(mesh.model, rest, wing.moved ? *wing.moved : rest, po);
  if (!wing.moved) wing.model.model.steps.clear();  // no second pose: the model without a load
  out["model"] = wing.model.to_json();
  if (second && second->hu) {
    const fem::PatagiumVoxels fold = fem::patagium_voxels(
        *second->hu, second->skin, second->bone, side, wing.moved->shoulder, wing.moved->elbow, wing.moved->wrist, vo);
    wing.second_pose_fold_mm = fold.centres_mm;
    out["second_pose_fold"] = fold.to_json();
  }
  const fem::FemModel& model = wing.model.model;
  const std::string base = "patagium/" + side;
  c.run_dir.write_output(base + ".inp", fem::calculix_deck(model));
  c.run_dir.write_output(base + ".msh", fem::write_gmsh_msh41(model));
  c.run_dir.write_output(base + ".feb", fem::write_febio_feb(model));
  io::write_vtu(c.run_dir.output_path(base + "_mesh.vtu"), model_grid(model));
  c.run_dir.record_output(base + "_mesh.vtu");
  for (auto& image : write_patagium_mesh_pictures(c, wing, mesh.quality, mo)) images.push_back(image);
  return wing;
}

}  // namespace

StageDefinition patagium_stage() {
  StageDefinition s;
  s.name = kStage;
  s.version = 2;  // 2: the solve moved to patagium_fem
  s.summary =
      "the patagium of each wing from the CT and the rig: its voxels, a slab meshed by TetGen, the FEM model "
      "(attachments, ligament, neo-Hookean materials, with a second pose the load) -> patagium/<side>.inp, .msh, "
      ".feb, _mesh.vtu; solved by patagium_fem";
  s.consumes = {"volume", "skin_mask", "bone_mask", "thresholds"};
  s.optional_consumes = {"rig", "second_pose", "motion_cycle"};
  s.produces = {"patagium_models"};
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
      number_option("tetgen_time_limit_s", mo.time_limit_s, 1.0, 1e6, "s",
                    "TetGen's time limit per wing (it runs in a child process, stopped when the limit passes)"),
      number_option("max_step_deg", po.max_step_deg, 1.0, 90.0, "deg", "the largest bone rotation of one load step"),
      input_path_option("materials",
                        "the materials file (configs/materials/patagium.yaml: shear and bulk moduli per element set, "
                        "MPa, with sources); empty: the same values built in"),
      input_path_option("second_pose_joints",
                        "markups (.mrk.json or .fcsv) of the joint centres in a second pose, used instead of the rig "
                        "stage's second pose; empty: the rig stage's (rig.second_pose), or no load without one"),
      optional_number_option("wingbeat_phase", 0.0, 1.0, "",
                             "load the model with the wingbeat's pose at this phase of its cycle (0: the cycle's "
                             "start; the nearest frame) instead of a second scan's; needs the wingbeat stage"),
      input_path_option("second_pose_scan",
                        "the second pose's scan, whose fold the solved membrane is compared with; empty: the rig "
                        "stage's rig.second_pose"),
  };
  s.estimate = [](EstimateContext& c) {
    std::uint64_t second = 0;  // a second scan's int16 volume and two masks
    if (c.header && !c.options.text("second_pose_scan").empty())
      second = static_cast<std::uint64_t>(c.header->geometry.voxel_count()) * 4;
    return MemoryEstimate{(1ull << 30) + second, 256ull << 20};
  };
  s.run = [](StageContext& c) {
    const rig::Rig rig = read_rig(c, kStage);
    const std::string sides = c.options.text("sides");
    const std::optional<SecondPoseInput> second = second_pose_input(c);
    c.metrics["second_pose"] = second ? nlohmann::json(second->joints_source) : nlohmann::json(nullptr);
    c.metrics["second_pose_scan_fold"] = second && second->hu;
    PatagiumModels wings;
    nlohmann::json images = nlohmann::json::array();
    std::vector<std::string> failures;
    for (const std::string side : {"l", "r"}) {
      if ((side == "l" && sides == "right") || (side == "r" && sides == "left")) continue;
      try {
        const fem::WingJointCentres rest = rig_wing(rig, side);
        nlohmann::json metrics;
        wings.push_back(wing_patagium(c, side, rest, second ? &*second : nullptr, rig.axes, metrics, images));
        c.metrics[side] = metrics;
      } catch (const InvalidInputError& e) {
        // One wing without a patagium (a damaged or folded wing) does not stop the other.
        c.warnings.push_back(fmt::format("{} wing: {}", side, e.what()));
        c.metrics[side] = {{"error", e.what()}};
        failures.push_back(fmt::format("{} wing: {}", side, e.what()));
      }
    }
    if (wings.empty())
      throw InvalidInputError(fmt::format("patagium: no wing could be modelled: {}", fmt::join(failures, "; ")));
    c.metrics["images"] = images;
    c.artifacts.put("patagium_models", std::move(wings));
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
