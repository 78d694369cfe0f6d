// The bilateral (midsagittal) symmetry plane of a specimen from its surface meshes (mm, LPS), how far it
// can be trusted, and how asymmetric the specimen is about it.
//
// The plane is fitted to what is symmetric, so that one wing posed differently or a damaged side does not
// tilt it (docs/symmetry.md has the method and the criteria in full):
//  0. Samples: points spread evenly by area over all meshes, each weighted by centrality (1 within the
//     central half of the samples, falling as (R / r)^2 beyond), so that body and head dominate.
//  1. Starts: the principal axes of the whole surface, those of its central half (without the wings'
//     lever arm) and a Fibonacci set of directions over the hemisphere, each with the offsets about which
//     the samples' projections are most nearly symmetric. Each is scored by the mean mirror distance of the
//     best third of the samples (a least-trimmed-squares-like score: most of the surface may disagree).
//  2. The best distinct starts and every principal axis are refined by a pattern search on that score,
//     then by a trimmed ICP with Ceres: the mirrored samples are matched to their closest points on the
//     surface; a pair counts only while its distance is within a threshold that shrinks each round to
//     `inlier_distance_voxels` and the surface normals agree (within 45 deg, Rusinkiewicz & Levoy 2001);
//     the plane minimises the Cauchy-robust, centrality-weighted sum of point-to-plane residuals of those
//     pairs (Chen & Medioni 1992), normal on ceres::SphereManifold<3>.
//  3. The plane with the largest support (inliers counted by how closely they agree, weighted by
//     centrality) wins; it is refined on all samples and restarted from eight starts turned 3 and 8 deg
//     away: one that finds more support replaces it, the 3 deg ones measure its stability.
//
// Failure (SolverError) only when no plane can be found: flat input, no plane whose support reaches
// `min_inlier_fraction`, inliers that agree only loosely (`max_inlier_spread`: a smooth blob), or several
// distinct planes that fit about as well (a sphere, a box).
// An asymmetric specimen is not a failure: its plane comes with the inlier figures, the trust verdict and
// per-vertex asymmetry (surface/asymmetry_regions.h summarises it into disagreeing patches).
//
// Lengths are in voxels of the scan (voxel_size_mm), so the rules do not depend on the specimen's size;
// with voxel_size_mm = 0 the unit is 0.5 % of the bounding-box diagonal.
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
#include "surface/asymmetry_regions.h"
#include "surface/mesh_distance.h"

namespace ivorybill::surface {

struct SymmetryPlaneOptions {
  int max_iterations = 40;                // ICP rounds per refinement at most (closest points found again each round)
  int max_points = 20000;                 // sample vertices per fit (evenly strided over all meshes)
  double voxel_size_mm = 0.0;             // the length unit of the rules below; 0: 0.5 % of the bounding-box diagonal
  double robust_loss_scale_voxels = 1.0;  // Cauchy scale of the inliers' point-to-plane residuals
  // A sample is an inlier when its mirror image lies within this distance of the surface and the surface
  // normals there agree within 45 deg.
  double inlier_distance_voxels = 2.0;
  // No detectable symmetry when the best plane's support (its inlier fraction, weighted toward the centre)
  // is below this, or
  // when its inliers agree only loosely: their RMS mirror distance above this fraction of the inlier
  // distance (the symmetric part of a specimen agrees to its noise, near 0; a smooth shape without
  // symmetry spreads its chance agreements over the whole inlier distance, a uniform spread is 0.58).
  double min_inlier_fraction = 0.25;
  double max_inlier_spread = 0.4;
  // Ambiguous (no single bilateral plane) when a second plane more than 15 deg from the best has at least
  // this fraction of the best one's inliers (and passes min_inlier_fraction): a sphere, a box.
  double ambiguity_ratio = 0.85;
  // Trust (required when one side is to be mirrored onto the other):
  double min_body_inlier_fraction = 0.5;  // inliers among the central half of the samples (body and head)
  double max_inlier_rms_voxels = 0.5;     // RMS mirror distance of the inliers
  double max_instability_deg = 0.25;      // largest turn of the plane when restarted from nearby starts
  double stability_start_deg = 3.0;       // how far those restarts are turned away from the fitted plane
  double convergence_angle_rad = 1e-6;    // stop when the normal turns less than this in a round ...
  double convergence_offset_mm = 1e-5;    // ... and the plane moves less than this
  bool compute_asymmetry = true;          // per-vertex distance of each mesh to its mirror image, and its regions
  AsymmetryRegionOptions regions;         // thresholds of the asymmetry regions (voxels)

  std::string validate() const;  // "" or what is wrong
};

// Whether the plane can be used to mirror one side onto the other, by the criteria of the options.
struct SymmetryTrust {
  bool trustworthy = false;
  std::vector<std::string> reasons;  // each criterion missed, with its value and limit
  nlohmann::json to_json() const;
};

// A refined candidate plane (the chosen one included).
struct SymmetryCandidate {
  std::string start;               // where it started: "principal axis 0", "central axis 1", "direction 17"
  glm::dvec3 normal{0.0};          // unit, toward +x
  double inlier_fraction = 0.0;    // support, on the refinement samples
  double angle_to_best_deg = 0.0;  // to the chosen plane
};

struct SymmetryPlaneResult {
  Plane plane;                   // unit normal toward +x (LPS L), point = the inliers' centroid projected onto it
  double voxel_size_mm = 0.0;    // the unit used (given or automatic)
  double rms_residual_mm = 0.0;  // RMS point-to-plane residual, all samples
  double median_abs_residual_mm = 0.0;  // median |point-to-plane residual|, all samples
  double inlier_fraction = 0.0;  // samples whose mirror image lies on the surface (inlier_distance_voxels, normals)
  double support = 0.0;          // the same weighted by centrality (what the planes are compared by)
  double body_inlier_fraction = 0.0;  // the same among the central half of the samples
  double inlier_rms_mm = 0.0;         // RMS mirror distance of the inliers
  double stability_deg = 0.0;         // largest angle between the plane and its restarts
  int iterations = 0;                 // ICP rounds of the final refinement
  int samples = 0;
  int starts = 0;                   // start normals scored
  std::string start;                // the winning candidate's start
  double start_to_final_deg = 0.0;  // how far the refinement turned the normal from that start
  std::vector<SymmetryCandidate> candidates;
  SymmetryTrust trust;
  std::vector<MeshDistanceResult> asymmetry;        // per input mesh: |distance| of each vertex to the mirrored mesh
  std::vector<AsymmetrySummary> asymmetry_regions;  // per input mesh: vertices beyond the threshold, patches

  nlohmann::json to_json() const;  // plane, residuals, trust, candidates, asymmetry summaries (no per-vertex values)
};

// Fits the plane to all the given meshes together (e.g. skin and skeleton). InvalidInputError when there
// is nothing to fit (no triangles, zero area, too few vertices); SolverError when the plane is not
// identifiable (a flat shape, several planes that fit equally, no detectable symmetry) or Ceres fails;
// ConfigError on invalid options.
SymmetryPlaneResult fit_symmetry_plane(const std::vector<const TriMesh*>& meshes,
                                       const SymmetryPlaneOptions& options = {}, const ProgressCallback& progress = {});
SymmetryPlaneResult fit_symmetry_plane(const TriMesh& mesh, const SymmetryPlaneOptions& options = {},
                                       const ProgressCallback& progress = {});

// Angle between two planes' normals, ignoring their sense (degrees), and the distance of b's point to
// plane a (mm): the two figures a fitted plane is judged by.
double plane_angle_deg(const Plane& a, const Plane& b);
double plane_offset_mm(const Plane& a, const Plane& b);

}  // namespace ivorybill::surface
