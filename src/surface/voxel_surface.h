// The surface of a set of voxels as marching cubes sees their 0/1 mask (scaled to 0/100, cut at 50): vertices at
// the voxel-face midpoints, where rig::bone_surface_points puts a bone's points, so that a bone's points and its
// mesh agree (the rig's per-bone meshes, the target surface of pose tracking).
#pragma once

#include <array>
#include <cstdint>
#include <functional>

#include "core/image.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

// The voxels `inside(i, j, k, linear index)` accepts within the index box [lo, hi] (inclusive, clamped to the
// grid `g`). Empty when the box is empty or holds no such voxel; else the isosurface (InvalidInputError when the
// box is too thin for one).
TriMesh voxel_set_surface(const ImageGeometry& g, std::array<std::int64_t, 3> lo, std::array<std::int64_t, 3> hi,
                          const std::function<bool(std::int64_t, std::int64_t, std::int64_t, std::size_t)>& inside);

}  // namespace ivorybill::surface
