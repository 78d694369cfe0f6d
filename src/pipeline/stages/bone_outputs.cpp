#include "pipeline/stages/bone_outputs.h"

#include <array>
#include <map>

#include <fmt/format.h>

#include "core/error.h"
#include "core/label_boxes.h"
#include "io/mesh_writer.h"
#include "io/slicer_segmentation.h"
#include "qa/joint_render.h"
#include "surface/smoothing.h"
#include "surface/voxel_surface.h"

namespace ivorybill::pipeline::stages {
namespace {

// The surface of the voxels labelled `label` within their box (voxel indices) grown by 2 voxels
// (surface::voxel_set_surface: vertices where bone_surface_points puts the points).
TriMesh label_mesh(const LabelMap& labels, std::uint8_t label, const std::array<std::int64_t, 3>& lo,
                   const std::array<std::int64_t, 3>& hi) {
  return surface::voxel_set_surface(
      labels.geometry, {lo[0] - 2, lo[1] - 2, lo[2] - 2}, {hi[0] + 2, hi[1] + 2, hi[2] + 2},
      [&](std::int64_t, std::int64_t, std::int64_t, std::size_t v) { return labels.voxels[v] == label; });
}

// A bone's name in pictures and segmentations: its own, or "unnamed_<label>".
std::string display_name(const rig::SeparatedBone& b) {
  return b.name.empty() ? fmt::format("unnamed_{}", b.label) : b.name;
}

}  // namespace

std::vector<NamedBoneMesh> named_bone_meshes(const rig::BoneSeparationResult& sep) {
  std::vector<NamedBoneMesh> out;
  surface::SmoothingOptions so;
  so.iterations = 20;
  for (const auto& b : sep.bones) {
    NamedBoneMesh m;
    m.label = b.label;
    m.name = display_name(b);
    m.colour = b.name.empty() ? glm::dvec3(0.75) : qa::categorical_colour(out.size());
    try {
      m.mesh = surface::smooth_mesh(label_mesh(sep.labels, b.label, b.bbox_min, b.bbox_max), so);
    } catch (const InvalidInputError&) {
      continue;  // a piece too small to give a surface
    }
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<NamedBoneMesh> tracked_bone_meshes(const LabelMap& labels, const std::vector<NamedBoneMesh>& first) {
  const std::array<VoxelBox, 256> box = label_boxes(labels);
  std::vector<NamedBoneMesh> out;
  for (const NamedBoneMesh& f : first) {
    if (box[f.label].empty()) continue;
    NamedBoneMesh m{f.label, f.name, f.colour, {}};
    try {
      m.mesh = label_mesh(labels, f.label, box[f.label].lo, box[f.label].hi);
    } catch (const InvalidInputError&) {
      continue;
    }
    out.push_back(std::move(m));
  }
  return out;
}

void write_bone_segmentation(RunDirectory& run_dir, const LabelMap& labels, const rig::BoneSeparationResult& sep,
                             const std::vector<NamedBoneMesh>& meshes, const std::string& file) {
  std::map<std::string, glm::dvec3> colour;
  for (const auto& m : meshes) colour[m.name] = m.colour;
  std::array<bool, 256> present{};
  for (const std::uint8_t v : labels.voxels) present[v] = true;
  std::vector<io::Segment> segments;
  for (const auto& b : sep.bones) {
    if (!present[b.label]) continue;
    const std::string name = display_name(b);
    const auto it = colour.find(name);
    segments.push_back({name, b.label, it == colour.end() ? glm::dvec3(0.75) : it->second});
  }
  io::write_segmentation_nrrd(run_dir.output_path(file), labels, segments);
  run_dir.record_output(file);
}

void write_named_bone_meshes(RunDirectory& run_dir, const std::vector<NamedBoneMesh>& meshes,
                             const rig::BoneSeparationResult& sep, const std::string& format) {
  const io::MeshFormat f = io::parse_mesh_format(format);
  for (const auto& m : meshes) {
    if (sep.bones[m.label - 1].name.empty()) continue;  // unnamed fragments: in bones.seg.nrrd only
    const std::string name = "bones/" + m.name + "." + format;
    io::write_mesh(run_dir.output_path(name), m.mesh, f,
                   {{"units", "mm"}, {"frame", "LPS"}, {"bone", m.name}, {"label", std::to_string(m.label)}});
    run_dir.record_output(name);
  }
}

}  // namespace ivorybill::pipeline::stages
