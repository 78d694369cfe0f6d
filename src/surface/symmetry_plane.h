// The bilateral (midsagittal) symmetry plane of a specimen from its surface meshes (mm, LPS), and how
// asymmetric the specimen is about it.
//
// Method: a start from the principal axes of the surface (the normal of a mirror plane of a symmetric
// shape is an eigenvector of its covariance), choosing the axis whose mirror image fits best; then an
// ICP-style refinement with Ceres: mirrored sample points are matched to their closest points on the
// surface, and the plane minimises the robust (Cauchy) sum of point-to-plane residuals, with the normal
// on ceres::SphereManifold<3>. The robust loss lets asymmetric parts (the phantom's keel is yawed 4 deg,
// a real specimen has damage) count little.
//
// Sides: the fitted normal is made to point toward +x of LPS, the specimen's left when it was scanned
// in the patient frame (the phantom: body left -> +x, docs/phantom.md). So the positive side of the
// plane, dot(normal, x - point) > 0, is the left half; KeepSide::positive keeps the left.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/plane.h"
#include "core/progress.h"
#include "core/tri_mesh.h"
#include "surface/mesh_distance.h"

namespace ivorybill::surface {

struct SymmetryPlaneOptions {
  int max_iterations = 40;            // ICP rounds (closest points found again each round)
  double robust_loss_scale_mm = 1.0;  // Cauchy loss scale: residuals far beyond it barely pull
  int max_points = 20000;             // sample vertices per fit (evenly strided over all meshes)
  // No detectable symmetry when the median |residual| of the fitted plane exceeds this fraction of the
  // bounding-box diagonal (e.g. 0.005 of a 300 mm specimen: 1.5 mm).
  double max_median_residual_fraction = 0.005;
  // Principal planes whose mirror fit (mean distance) is within this factor of the best one's are refined
  // too; if two distinct (> 5 deg apart) refined planes both pass the no-symmetry test the shape is
  // ambiguous (a sphere or a box has several mirror planes) and the fit fails.
  double min_candidate_contrast = 1.5;
  double convergence_angle_rad = 1e-6;  // stop when the normal turns less than this in a round ...
  double convergence_offset_mm = 1e-5;  // ... and the plane moves less than this
  double voxel_size_mm = 1.0;           // unit of the *_voxels figures of the asymmetry summary
  bool compute_asymmetry = true;        // per-vertex distance of each mesh to its mirror image

  std::string validate() const;  // "" or what is wrong
};

struct SymmetryPlaneResult {
  Plane plane;                          // unit normal toward +x (LPS L), point = surface centroid projected
  double rms_residual_mm = 0.0;         // RMS of the final point-to-plane residuals (all samples)
  double median_abs_residual_mm = 0.0;  // median |residual|: the figure the no-symmetry test uses
  double robust_rms_residual_mm = 0.0;  // RMS over residuals within 3 loss scales (the symmetric part)
  double inlier_fraction = 0.0;         // samples with |residual| within 3 loss scales
  int iterations = 0;
  int samples = 0;
  int start_axis = 0;                         // principal axis the chosen plane started from (0: largest variance)
  std::array<double, 3> candidate_fit_mm{};   // mean mirror distance of each principal-axis plane
  double start_to_final_deg = 0.0;            // how far the refinement turned the normal from the start
  std::vector<MeshDistanceResult> asymmetry;  // per input mesh: |distance| of each vertex to the mirrored mesh

  nlohmann::json to_json() const;  // plane, residuals, start, asymmetry summaries (no per-vertex values)
};

// Fits the plane to all the given meshes together (e.g. skin and skeleton). InvalidInputError when there
// is nothing to fit (no triangles, zero area, too few vertices); SolverError when the plane is not
// identifiable (a flat shape, several planes that fit equally, no detectable symmetry: median residual
// above the limit) or Ceres fails; ConfigError on invalid options.
SymmetryPlaneResult fit_symmetry_plane(const std::vector<const TriMesh*>& meshes,
                                       const SymmetryPlaneOptions& options = {}, const ProgressCallback& progress = {});
SymmetryPlaneResult fit_symmetry_plane(const TriMesh& mesh, const SymmetryPlaneOptions& options = {},
                                       const ProgressCallback& progress = {});

// Angle between two planes' normals, ignoring their sense (degrees), and the distance of b's point to
// plane a (mm): the two figures a fitted plane is judged by.
double plane_angle_deg(const Plane& a, const Plane& b);
double plane_offset_mm(const Plane& a, const Plane& b);

}  // namespace ivorybill::surface
