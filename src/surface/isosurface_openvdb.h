// Internal to the surface target: the OpenVDB isosurface path, kept in its own translation unit because
// OpenVDB's VolumeToMesh.h is slow to compile. Use extract_isosurface() (isosurface.h) instead.
#pragma once

#include "core/image.h"
#include "core/progress.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface::detail {

// Mesh in continuous voxel index space (i, j, k), CCW seen from the HU > isovalue side's outside.
// An empty mesh when the isovalue selects no surface (the caller words the error).
TriMesh openvdb_isosurface_index_space(const Volume& field, double isovalue_hu, double adaptivity,
                                       const ProgressCallback& progress);

}  // namespace ivorybill::surface::detail
