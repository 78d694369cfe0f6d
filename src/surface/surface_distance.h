// Accuracy of a reconstructed surface against a known true surface given as a signed distance function
// (phantom truth): distances in mm and in voxels, area-weighted over the surface.
#pragma once

#include <cstddef>
#include <functional>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct SurfaceDistanceStats {
  double mean_mm = 0.0;  // area-weighted mean of |sdf|
  double p95_mm = 0.0;   // area-weighted 95th percentile of |sdf|
  double max_mm = 0.0;   // largest |sdf| over all samples
  double mean_voxels = 0.0, p95_voxels = 0.0, max_voxels = 0.0;  // the same divided by voxel_size_mm
  double voxel_size_mm = 0.0;
  std::size_t samples = 0;

  nlohmann::json to_json() const;
};

// The voxel size the voxel units use: the geometric mean of the spacings, (sx*sy*sz)^(1/3), i.e. the edge of
// a cube of one voxel's volume. For anisotropic scans it lies between the finest and coarsest spacing.
double distance_voxel_size_mm(const ImageGeometry& geometry);

// |sdf_mm| (mm, LPS positions) sampled at every referenced vertex and at `samples_per_triangle` fixed
// interior points of every triangle. Weights: each triangle's area is shared equally among its interior
// samples and, separately, a third of it goes to each of its corners; both halves count equally.
// sdf_mm is called concurrently from TBB threads: it must be thread-safe.
// InvalidInputError on an empty mesh, ConfigError on voxel_size_mm <= 0 or samples_per_triangle < 0.
SurfaceDistanceStats distance_to_sdf(const TriMesh& mesh, const std::function<double(const glm::dvec3&)>& sdf_mm,
                                     double voxel_size_mm, int samples_per_triangle = 3);

}  // namespace ivorybill::surface
