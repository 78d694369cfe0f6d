// Smoothing of isosurface meshes: windowed sinc (Taubin et al. 1996, "Optimal surface smoothing as filter
// design"), vtkWindowedSincPolyDataFilter. It is a low-pass filter on the mesh signal: staircase
// ("terracing") noise of voxel size goes, shape above the pass band stays, and — unlike Laplacian
// smoothing — the mesh shrinks only slightly. Connectivity is unchanged: same vertices, same triangles.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct SmoothingOptions {
  int iterations = 20;  // degree of the Chebyshev polynomial approximating the filter; 10..50 typical
  // Pass band k_PB in (0, 2): the normalized frequency kept unchanged. VTK's coordinates are normalized
  // to the unit cube first, so this does not depend on the mesh's size in mm. 0.1 removes voxel
  // staircases; lower values smooth more (0.01 is very smooth), values above ~0.5 barely smooth.
  double passband = 0.1;
  // Restore each connected component's enclosed volume to that before smoothing (see `correction`). Per
  // component, because a skeleton is many bones and a global factor would let a shrinking thin bone
  // borrow volume from the skull. Components with (near) zero enclosed volume, i.e. open patches, and
  // specks the filter collapsed beyond a plausible correction are left as smoothed (and counted).
  bool preserve_volume = true;
  // How a component's volume is restored (when preserve_volume):
  //  normal_offset: move every vertex along its area-weighted normal by one distance per component,
  //    d = (V_before - V_after) / area, repeated until the volume matches (Newton on V(d)). The length of
  //    a thin bone is unchanged; only its girth regains what the filter took. Applied while |d| stays
  //    within the component's mean edge length.
  //  rescale: scale uniformly about the centroid by cbrt(V_before / V_after) — also lengthens a bone.
  //    Applied while the volume ratio is within 2x.
  enum class Correction { normal_offset, rescale };
  Correction correction = Correction::normal_offset;
  // Largest allowed relative change of enclosed volume, |V_after - V_before| / |V_before|, of the whole
  // mesh and of each component holding at least min_budget_fraction of the mesh's |volume|.
  // smooth_mesh_within_budget refuses (InvalidInputError) when it is exceeded; smooth_mesh ignores it.
  double volume_budget = 0.005;       // 0.5 %
  double min_budget_fraction = 1e-3;  // smaller specks are reported, not enforced

  std::string validate() const;
};

struct SmoothingResult {
  TriMesh mesh;
  double volume_before_mm3 = 0.0;  // signed enclosed volume (sum over components)
  double volume_after_mm3 = 0.0;
  double relative_change = 0.0;                   // (after - before) / |before|
  double max_component_relative_change = 0.0;     // largest |change| among budgeted components
  std::int64_t components = 0;
  std::int64_t corrected_components = 0;          // components whose volume was restored
  std::int64_t uncorrected_components = 0;        // open patches, specks or implausible ratios left as smoothed
  // With preserve_volume: components still outside the budget after the correction, given back their
  // unsmoothed positions (so the budget holds for every closed piece).
  std::int64_t restored_components = 0;
  double volume_budget = 0.0;
  bool within_budget = false;

  nlohmann::json to_json() const;
};

// Smooths and restores volume as options say; reports the volumes. Never throws for the budget.
SmoothingResult smooth_mesh_measured(const TriMesh& mesh, const SmoothingOptions& options,
                                     const ProgressCallback& progress = {});
// As smooth_mesh_measured, then InvalidInputError naming the change, the component and the budget when the
// whole mesh or a budgeted component changed volume by more than options.volume_budget.
SmoothingResult smooth_mesh_within_budget(const TriMesh& mesh, const SmoothingOptions& options,
                                          const ProgressCallback& progress = {});

// ConfigError on invalid options; an empty mesh is returned unchanged.
TriMesh smooth_mesh(const TriMesh& mesh, const SmoothingOptions& options, const ProgressCallback& progress = {});

}  // namespace ivorybill::surface
