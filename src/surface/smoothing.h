// Smoothing of isosurface meshes: windowed sinc (Taubin et al. 1996, "Optimal surface smoothing as filter
// design"), vtkWindowedSincPolyDataFilter. It is a low-pass filter on the mesh signal: staircase
// ("terracing") noise of voxel size goes, shape above the pass band stays, and — unlike Laplacian
// smoothing — the mesh shrinks only slightly. Connectivity is unchanged: same vertices, same triangles.
#pragma once

#include <string>

#include "core/progress.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct SmoothingOptions {
  int iterations = 20;  // degree of the Chebyshev polynomial approximating the filter; 10..50 typical
  // Pass band k_PB in (0, 2): the normalized frequency kept unchanged. VTK's coordinates are normalized
  // to the unit cube first, so this does not depend on the mesh's size in mm. 0.1 removes voxel
  // staircases; lower values smooth more (0.01 is very smooth), values above ~0.5 barely smooth.
  double passband = 0.1;
  // Rescale each connected component about its own vertex centroid (uniformly, by the cube root of the
  // volume ratio) so that its enclosed volume is that before smoothing. Per component, because a
  // skeleton is many bones and a global factor would let a shrinking thin bone borrow volume from the
  // skull. Components with (near) zero enclosed volume, i.e. open patches, are left as smoothed.
  bool preserve_volume = true;

  std::string validate() const;
};

// ConfigError on invalid options; an empty mesh is returned unchanged.
TriMesh smooth_mesh(const TriMesh& mesh, const SmoothingOptions& options, const ProgressCallback& progress = {});

}  // namespace ivorybill::surface
