// Stage `skinning`: the specimen's skin moved with the wingbeat (docs/skinning.md). The wingbeat's cycle gets roll
// joints that spread the humerus's and the forearm's twist along them; the skin mesh (the animation mesh when
// the animation_mesh stage ran, else the skin surface) is bound to the cycle's bones by bone-heat weights (or
// weights painted by a user, read back from a .vtp); every frame of the cycle is skinned by linear-blend or
// dual-quaternion skinning; and the result is measured (enclosed volume, triangles turned inside out, bone
// vertices outside the skin, the cross-sections at the elbow and mid-forearm over the cycle), pictured, and
// exported as a glTF 2.0 binary with the skin, the bone meshes and the animation.
// Outputs under wingbeat/: skin_weights.vtp, skin.pvd with skin/skin_NNNN.vtp, specimen.glb, and the metrics.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/mesh_writer.h"
#include "io/pvd_collection.h"
#include "motion/bone_attachment.h"
#include "motion/gltf_export.h"
#include "motion/skin_bones.h"
#include "motion/skin_deformation.h"
#include "motion/skin_measures.h"
#include "motion/skin_weights.h"
#include "motion/twist_joints.h"
#include "pipeline/stages/bone_outputs.h"
#include "pipeline/stages/skinning_report.h"
#include "pipeline/stages/stages.h"

namespace ivorybill::pipeline::stages {
namespace {

using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// Painted weights: a .vtp of the same skin with one point array per joint.
motion::SkinBinding painted_binding(const std::string& file, const TriMesh& skin) {
  io::VertexArrays arrays;
  const TriMesh painted = io::read_vtp_with_arrays(file, arrays);
  if (painted.vertices.size() != skin.vertices.size())
    throw InvalidInputError(
        fmt::format("{}: {} vertices, the skin mesh has {}: paint the skin_weights.vtp this run "
                    "wrote (or one of the same mesh)",
                    file, painted.vertices.size(), skin.vertices.size()));
  std::vector<std::string> joints;
  std::vector<std::vector<float>> weights;
  for (auto& [name, values] : arrays) {
    joints.push_back(name);
    weights.push_back(std::move(values));
  }
  if (joints.empty()) throw InvalidInputError(fmt::format("{}: no per-vertex weight arrays in the file", file));
  try {
    return motion::binding_from_dense(joints, weights);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(fmt::format("{}: {}", file, e.what()));
  }
}

// The binding as one array per joint (the file a user paints).
io::VertexArrays dense_arrays(const motion::SkinBinding& b) {
  io::VertexArrays out;
  for (const std::string& j : b.joints) out.emplace_back(j, std::vector<float>(b.vertex_count(), 0.0f));
  for (std::size_t v = 0; v < b.vertex_count(); ++v)
    for (int k = 0; k < motion::kMaxInfluences; ++k)
      if (b.weight[v][static_cast<std::size_t>(k)] > 0.0f)
        out[b.joint_index[v][static_cast<std::size_t>(k)]].second[v] += b.weight[v][static_cast<std::size_t>(k)];
  return out;
}

// The bones that carry weight: the cycle's, those along a rolled bone (the humerus's shoulder and arm_turn, the
// forearm's elbow, ulna and radius) replaced by the segments between its roll joints.
std::vector<motion::SkinBone> bones_with_roll_segments(const motion::MotionCycle& cycle,
                                                       const motion::RollJointOptions& roll, bool patagium) {
  motion::SkinBoneOptions so;
  if (!patagium)
    for (const auto& j : cycle.joints)
      if (j.name.find("patagium") != std::string::npos) so.exclude.push_back(j.name);
  std::vector<motion::SkinBone> bones = motion::skin_bones(cycle, so);
  if (roll.humerus_roll_joints <= 0) return bones;
  for (const motion::RollBone& rb : motion::wing_roll_bones(cycle, roll)) {
    const glm::dvec3 p(cycle.joints[static_cast<std::size_t>(cycle.index(rb.proximal))].rest_world[3]);
    const glm::dvec3 d(cycle.joints[static_cast<std::size_t>(cycle.index(rb.distal))].rest_world[3]);
    const glm::dvec3 axis = d - p;
    const double len2 = glm::dot(axis, axis);
    std::erase_if(bones, [&](const motion::SkinBone& b) {
      const double t = glm::dot(b.start - p, axis) / len2;  // starts on [P, D): along this bone
      return t > -1e-9 && t < 1.0 - 1e-9 && glm::length(b.start - (p + t * axis)) < 1e-6;
    });
  }
  for (const auto& [joint, segment] : motion::roll_bone_segments(cycle, roll))
    bones.push_back({joint, segment.first, segment.second});
  return bones;
}

}  // namespace

StageDefinition skinning_stage() {
  StageDefinition s;
  s.name = "skinning";
  s.version = 1;
  s.summary =
      "the skin moved with the wingbeat: roll joints, bone-heat (or painted) weights, linear-blend or dual-quaternion "
      "skinning of every frame, measured and pictured -> wingbeat/skin_weights.vtp, skin.pvd, specimen.glb";
  s.consumes = {"motion_cycle", "skin_mesh"};
  s.optional_consumes = {"bone_meshes"};
  s.produces = {};
  const motion::RollJointOptions roll;
  s.options = {
      choice_option(
          "weights", "bone_heat", {"bone_heat", "nearest_bone", "file"},
          "bone_heat: Baran & Popovic 2007 (heat diffusion from the nearest visible bone); nearest_bone: "
          "each vertex wholly on its nearest bone (the rigid baseline); file: painted weights (weights_file)"),
      input_path_option("weights_file",
                        "a .vtp of the skin mesh with one point array per joint (the skin_weights.vtp a run writes, "
                        "painted in ParaView or Blender): replaces the computed weights"),
      integer_option("roll_joints", roll.humerus_roll_joints, 0, 8, "",
                     "roll joints along the humerus and along the forearm that spread their long-axis twist"),
      boolean_option(
          "patagium_weights", true,
          "the patagium chain's joints carry weight (the skin of the leading edge stretches with the chord); "
          "false: that skin follows the wing's bones"),
      boolean_option("trunk_surfaces", true,
                     "the trunk's bone surfaces (sternum, thoracic spine, synsacrum) heat the skin for the root and "
                     "sacrum joints, so the body's skin stays with the body; false: the trunk's axis alone (the "
                     "surfaces come from the rig stage's bone meshes)"),
      choice_option("method", "linear_blend", {"linear_blend", "dual_quaternion"},
                    "the skinning of skin.pvd (the glTF is linear-blend, as glTF viewers skin)"),
      boolean_option("gltf", true, "write wingbeat/specimen.glb (glTF 2.0: skin, bone meshes, the animation)"),
      number_option("gltf_max_mb", 512.0, 1.0, 4095.0, "MB", "a larger glTF is refused before it is written"),
      boolean_option("pictures", true, "the weights on the skin, a filmstrip and the measures over the cycle"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{512ull << 20, 0}; };
  s.run = [](StageContext& c) {
    const auto t0 = clock_type::now();
    const TriMesh& skin = c.artifacts.get<TriMesh>("skin_mesh");
    const motion::MotionCycle& wingbeat = c.artifacts.get<motion::MotionCycle>("motion_cycle");
    const std::vector<NamedBoneMesh>* bones =
        c.artifacts.has("bone_meshes") ? &c.artifacts.get<std::vector<NamedBoneMesh>>("bone_meshes") : nullptr;

    // Roll joints, then the bones that carry weight.
    motion::RollJointOptions ro;
    ro.humerus_roll_joints = ro.forearm_roll_joints = static_cast<int>(c.options.integer("roll_joints"));
    const motion::MotionCycle cycle = ro.humerus_roll_joints > 0 ? motion::with_roll_joints(wingbeat, ro) : wingbeat;
    std::vector<motion::SkinBone> skin_bones =
        bones_with_roll_segments(cycle, ro, c.options.boolean("patagium_weights"));
    std::vector<motion::SkinBone> trunk_points;
    if (c.options.boolean("trunk_surfaces") && bones) {
      std::vector<std::pair<std::string, const TriMesh*>> meshes;
      for (const NamedBoneMesh& b : *bones) meshes.emplace_back(b.name, &b.mesh);
      trunk_points = motion::trunk_surface_points(meshes, cycle, skin_bones);
      skin_bones.insert(skin_bones.end(), trunk_points.begin(), trunk_points.end());
    }
    report_progress(c.progress, "weights", 0.05);

    // Weights.
    const auto tw = clock_type::now();
    const std::string mode = c.options.text("weights");
    motion::SkinBinding binding;
    std::vector<std::string> notes;
    motion::BoneHeatReport heat;
    if (mode == "file") {
      const std::string file = c.options.text("weights_file");
      if (file.empty()) throw ConfigError("skinning.weights is file but skinning.weights_file is empty");
      binding = painted_binding(file, skin);
    } else if (mode == "nearest_bone") {
      binding = motion::nearest_bone_weights(skin, skin_bones);
    } else {
      binding = motion::bone_heat_weights(skin, skin_bones, {}, &notes, &heat);
    }
    for (const auto& n : notes) c.warnings.push_back("skinning: " + n);
    for (const std::string& j : binding.joints)
      if (cycle.index(j) < 0)
        throw InvalidInputError(fmt::format("skinning: the weights name joint '{}', which the cycle lacks", j));
    const double weights_seconds = seconds_since(tw);
    io::write_vtp_with_arrays(c.run_dir.output_path("wingbeat/skin_weights.vtp"), skin, dense_arrays(binding),
                              {{"units", "mm"}, {"frame", "LPS"}, {"weights", mode}});
    c.run_dir.record_output("wingbeat/skin_weights.vtp");

    // Every frame skinned, written and measured.
    report_progress(c.progress, "skinning", 0.3);
    // The skinned frames (of the method asked for).
    const bool dqs = c.options.text("method") == "dual_quaternion";
    const auto ts = clock_type::now();
    std::vector<std::vector<glm::dvec3>> frames(cycle.frame_count());
    for (std::size_t f = 0; f < cycle.frame_count(); ++f)
      frames[f] =
          dqs ? motion::dual_quaternion(skin, binding, cycle, f) : motion::linear_blend(skin, binding, cycle, f);
    const double skinning_seconds = seconds_since(ts);
    std::vector<io::PvdEntry> entries;
    for (std::size_t f = 0; f < cycle.frame_count(); ++f) {
      const std::string rel = fmt::format("wingbeat/skin/skin_{:04d}.vtp", f);
      io::write_mesh(c.run_dir.output_path(rel), motion::deformed(skin, frames[f]), io::MeshFormat::vtp,
                     {{"units", "mm"}, {"frame", "LPS"}, {"time_s", fmt::format("{}", cycle.time_s(f))}});
      c.run_dir.record_output(rel);
      entries.push_back({cycle.time_s(f), 0, c.run_dir.output_path(rel)});
    }
    io::write_pvd(c.run_dir.output_path("wingbeat/skin.pvd"), entries);
    c.run_dir.record_output("wingbeat/skin.pvd");

    report_progress(c.progress, "measures", 0.6);
    std::vector<std::pair<int, const TriMesh*>> bone_meshes;
    if (bones)
      for (const NamedBoneMesh& b : *bones)
        if (const motion::BoneAttachment a = motion::attach_bone(b.name, cycle); a.joint_index >= 0)
          bone_meshes.emplace_back(a.joint_index, &b.mesh);
    const motion::SkinCycleMeasures measures = motion::measure_skin_cycle(skin, binding, cycle, frames, bone_meshes);
    c.metrics["measures"] = measures.to_json();

    if (c.options.boolean("gltf")) {
      report_progress(c.progress, "glTF", 0.7);
      const auto tg = clock_type::now();
      motion::GltfScene scene;
      scene.skin = &skin;
      scene.binding = &binding;
      scene.cycle = &cycle;
      if (bones)
        for (const NamedBoneMesh& b : *bones) {
          const motion::BoneAttachment a = motion::attach_bone(b.name, cycle);
          if (a.joint_index < 0 || b.mesh.empty()) continue;
          scene.rigid_meshes.emplace_back(a.joint, &b.mesh);
          scene.rigid_mesh_names.push_back(b.name);
        }
      motion::GltfOptions go;
      go.max_bytes = c.options.number("gltf_max_mb") * 1024.0 * 1024.0;
      const std::string glb = motion::gltf_binary(scene, go);
      c.run_dir.write_output("wingbeat/specimen.glb", glb);
      c.metrics["gltf"] = {{"bytes", glb.size()},
                           {"joints", cycle.joints.size()},
                           {"rigid_meshes", scene.rigid_meshes.size()},
                           {"seconds", seconds_since(tg)}};
    }
    nlohmann::json w = {{"mode", mode},
                        {"joints", binding.joints.size()},
                        {"vertices", binding.vertex_count()},
                        {"seconds", weights_seconds}};
    if (mode == "bone_heat")
      w["bone_heat"] = {{"fallback_vertices", heat.fallback_vertices},
                        {"unreached_pieces", heat.unreached_pieces},
                        {"degenerate_faces", heat.degenerate_faces},
                        {"joints_without_vertices", heat.joints_without_vertices},
                        {"trunk_surface_points", trunk_points.size()}};
    c.metrics["weights"] = w;
    c.metrics["roll_joints_per_bone"] = ro.humerus_roll_joints;
    c.metrics["method"] = c.options.text("method");
    c.metrics["frames"] = cycle.frame_count();
    c.metrics["skinning_seconds"] = skinning_seconds;
    if (c.options.boolean("pictures")) {
      report_progress(c.progress, "pictures", 0.8);
      c.metrics["images"] = write_skinning_pictures(c, skin, binding, cycle, frames, measures);
    }
    c.metrics["seconds"] = seconds_since(t0);
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
