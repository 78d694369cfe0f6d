// Where a mesh disagrees with its mirror image: from the per-vertex distance to the mirrored mesh, the
// share of the surface beyond a threshold and the connected patches of it (a wing held differently, a
// damaged side, the phantom's yawed keel), each with its area, centroid, side and distances.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/plane.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct AsymmetryRegionOptions {
  double threshold_voxels = 2.0;  // a vertex disagrees when its mirror distance exceeds this
  double min_area_voxels = 10.0;  // patches smaller than this many voxel faces (voxel_size^2) are only counted
  int max_regions = 10;           // patches listed at most (largest first)
  std::string validate() const;   // "" or what is wrong
};

struct AsymmetryRegion {
  std::size_t vertices = 0;
  double area_mm2 = 0.0;        // a third of each adjacent triangle's area per vertex
  glm::dvec3 centroid_mm{0.0};  // area-weighted, mm LPS
  double side_mm = 0.0;         // signed distance of the centroid to the plane (> 0: the positive side, LPS left)
  double mean_mm = 0.0;         // area-weighted mean mirror distance
  double max_mm = 0.0;
  nlohmann::json to_json(double voxel_mm) const;
};

struct AsymmetrySummary {
  double threshold_mm = 0.0;
  double voxel_size_mm = 0.0;
  std::size_t vertices = 0;
  std::size_t vertices_beyond = 0;
  double vertex_fraction_beyond = 0.0;
  double area_fraction_beyond = 0.0;
  std::size_t region_count = 0;          // all patches, small ones included
  std::vector<AsymmetryRegion> regions;  // the patches of at least min_area, largest first, at most max_regions
  nlohmann::json to_json() const;
};

// distance_mm: one value per vertex (mirror distance, mm). Patches are connected through triangle edges
// whose both ends disagree. InvalidInputError when the sizes differ; ConfigError on bad options or
// voxel_size_mm <= 0.
AsymmetrySummary asymmetry_regions(const TriMesh& mesh, const std::vector<double>& distance_mm, const Plane& plane,
                                   double voxel_size_mm, const AsymmetryRegionOptions& options = {});

}  // namespace ivorybill::surface
