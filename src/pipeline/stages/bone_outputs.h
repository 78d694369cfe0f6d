// What the rig stage writes of the separated bones: each bone's surface with the name and colour it has in the
// pictures and segmentations, the label maps as 3D Slicer segmentations, and the named bones' meshes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "core/tri_mesh.h"
#include "pipeline/run_directory.h"
#include "rig/bone_separation.h"

namespace ivorybill::pipeline::stages {

struct NamedBoneMesh {
  std::uint8_t label = 0;
  std::string name;  // the bone's name, or "unnamed_<label>"
  glm::dvec3 colour{0.75};
  TriMesh mesh;  // mm, LPS
};

// Each separated bone's surface (voxel faces, then lightly smoothed with its volume kept): named bones a
// categorical colour each, unnamed pieces grey. A piece too small to give a surface is left out.
std::vector<NamedBoneMesh> named_bone_meshes(const rig::BoneSeparationResult& separation);

// The same for a label map in the separation's label numbers (the second scan's voxels from pose tracking), each
// bone in the colour it has in `first`; voxel faces, unsmoothed.
std::vector<NamedBoneMesh> tracked_bone_meshes(const LabelMap& labels, const std::vector<NamedBoneMesh>& first);

// `file` in the run directory: `labels` as a 3D Slicer segmentation, one segment per bone of `separation` present
// in it, coloured as the bone of that name in `meshes` (grey when it has none there).
void write_bone_segmentation(RunDirectory& run_dir, const LabelMap& labels, const rig::BoneSeparationResult& separation,
                             const std::vector<NamedBoneMesh>& meshes, const std::string& file);

// bones/<name>.<format> for each named bone of `meshes` (mm, LPS; format as io::parse_mesh_format reads it).
void write_named_bone_meshes(RunDirectory& run_dir, const std::vector<NamedBoneMesh>& meshes,
                             const rig::BoneSeparationResult& separation, const std::string& format);

}  // namespace ivorybill::pipeline::stages
