// Decimation (simplification) of triangle meshes by quadric-error edge collapse, meshoptimizer's
// meshopt_simplify (~17x faster than vtkQuadricDecimation here, docs/building.md "Measured timings"). Collapses keep
// existing vertices (no new positions are computed), so the result's vertices are a subset of the input's, exact.
// Positions: mm LPS in and out.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct DecimationOptions {
  // Exactly one of target_triangles, target_vertices and reduction is set (non-zero).
  std::int64_t target_triangles = 0;  // triangles to keep
  // Vertices to keep (rigging tools count vertices). Reached within vertex_tolerance by re-running the
  // simplifier from the input with a corrected triangle target (V ~ F/2 + 2 per closed component).
  std::int64_t target_vertices = 0;
  double vertex_tolerance = 0.01;  // relative, for target_vertices
  double reduction = 0.0;          // fraction of triangles to remove, in (0, 1): 0.9 keeps 10 %
  // Largest allowed geometric deviation, mm. Collapses stop when the next would exceed it, so the target
  // may then not be reached (DecimationResult says what was). Infinity: the triangle target alone decides.
  double max_error_mm = std::numeric_limits<double>::infinity();
  // Keep vertices on open boundaries where they are (meshopt_SimplifyLockBorder): boundaries of a cropped
  // scan stay on the crop planes. No effect on closed meshes.
  bool lock_boundary = true;

  std::string validate() const;
};

struct DecimationResult {
  TriMesh mesh;
  std::int64_t triangles_before = 0;
  std::int64_t target_triangles = 0;
  std::int64_t triangles_after = 0;
  std::int64_t vertices_before = 0;  // referenced, after welding
  std::int64_t target_vertices = 0;  // 0 when the target was in triangles
  std::int64_t vertices_after = 0;
  int passes = 1;                    // simplifier runs (more than one only for target_vertices)
  std::int64_t pillows_removed = 0;  // back-to-back triangle pairs the collapses folded together, removed
  std::int64_t welded_vertices = 0;  // duplicate positions merged before simplifying
  double error_mm = 0.0;             // meshoptimizer's estimate of the largest deviation, mm

  nlohmann::json to_json() const;
};

// Welds coincident vertices (an STL-style triangle soup cannot be simplified), then simplifies.
// InvalidInputError when the mesh is empty or the target exceeds its triangle (or vertex) count (both named);
// ConfigError on invalid options.
DecimationResult decimate(const TriMesh& mesh, const DecimationOptions& options, const ProgressCallback& progress = {});
inline TriMesh decimate_mesh(const TriMesh& mesh, const DecimationOptions& options,
                             const ProgressCallback& progress = {}) {
  return decimate(mesh, options, progress).mesh;
}

}  // namespace ivorybill::surface
