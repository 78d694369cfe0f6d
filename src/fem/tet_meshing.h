// Quality tetrahedral meshing of a closed surface (mm) with TetGen 1.5: a constrained Delaunay mesh refined to a
// radius-edge bound (and, best effort, a minimum dihedral angle), optionally bounded in volume globally or per
// region, returned as a FemModel with positively oriented tetrahedra and one element set per region, together
// with quality statistics computed from the tetrahedra themselves. TetGen stays inside this target.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/tri_mesh.h"
#include "fem/fem_model.h"

namespace ivorybill::fem {

// A point strictly inside one region (a connected part of the enclosed solid): its tetrahedra go to an element
// set of this name.
struct RegionSeed {
  std::string name;
  glm::dvec3 point{0.0};        // mm
  double max_volume_mm3 = 0.0;  // this region's tetrahedron volume bound; 0 = only the global one
};

struct TetMeshOptions {
  // TetGen's -q bound on circumradius / shortest edge (TetGen's default is 2.0; below ~1.1 it may not terminate).
  double max_radius_edge = 1.4;
  // TetGen's -q/<deg> minimum dihedral angle; TetGen treats it as a target, not a guarantee.
  double min_dihedral_deg = 10.0;
  double max_volume_mm3 = 0.0;       // -a<v>: a bound on every tetrahedron's volume; 0 = none
  bool no_boundary_steiner = false;  // -Y: keep the surface's triangles as they are (no points added on it)
  // TetGen cannot be interrupted, so it runs in a forked child process that is killed after this many seconds
  // (wall time); a crash of TetGen's then ends the child, not the program. Must be > 0.
  double time_limit_s = 600.0;
  // false: TetGen runs in this process, with no time limit and no protection from its crashes (for debuggers
  // and profilers, or where the process's memory is too large to fork); the mesh is the same either way.
  bool run_in_child_process = true;
};

struct TetMeshQuality {
  std::int64_t tetrahedra = 0, nodes = 0;
  double min_volume_mm3 = 0.0, max_volume_mm3 = 0.0, median_volume_mm3 = 0.0, total_volume_mm3 = 0.0;
  double worst_radius_edge = 0.0;       // the largest circumradius / shortest edge over the tetrahedra
  double worst_min_dihedral_deg = 0.0;  // the smallest dihedral angle over the tetrahedra
  // Tetrahedra past the bounds asked (TetGen's bounds hold only where the input's angles allow: small angles
  // between input segments, as a thin slab's rim walls have, leave a few worse tetrahedra near them).
  std::int64_t above_radius_edge_bound = 0, below_dihedral_bound = 0;
  // Counts of all 6 dihedral angles of every tetrahedron in 10-degree bins: [0,10), [10,20), ..., [170,180].
  std::vector<std::int64_t> dihedral_histogram;
  // Counts of radius-edge ratios in bins of 0.25 from 0.5 (a regular tetrahedron's is 0.61): [0.5, 0.75), ...,
  // [4.75, 5), and the last bin [5, inf).
  std::vector<std::int64_t> radius_edge_histogram;
  std::int64_t flipped = 0;  // tetrahedra TetGen returned negatively oriented (their nodes 0 and 1 swapped)
  double tetgen_seconds = 0.0, seconds = 0.0;

  nlohmann::json to_json() const;
};

struct TetMeshResult {
  // Nodes (only those of the tetrahedra), positive tetrahedra, one element set per seed in seed order (empty
  // material: the caller assigns materials) plus "UNASSIGNED" for tetrahedra of no seeded region when there are
  // any; no node sets, materials or steps.
  FemModel model;
  std::vector<std::int32_t> region_of_tet;  // the seed index of each tetrahedron, -1 for UNASSIGNED
  TetMeshQuality quality;
  std::string switches;  // TetGen's switch string used, e.g. "pq1.4/10a2AQ"
};

// InvalidInputError for an empty surface, an index out of range, a degenerate triangle, a non-finite vertex,
// an open or non-manifold surface (an edge not shared by exactly two triangles), a seed outside the surface, or
// TetGen's refusal (the reason in words and the switch string), or a tetrahedron of ~zero volume in the output;
// ConfigError for options out of range; ResourceError when TetGen runs out of memory, does not finish within
// time_limit_s (the message says what to loosen) or no child process can be started; InvalidInputError when
// TetGen crashes (a signal ends its child process; the message names the signal and the switches).
// interior_triangles: facets inside the solid (indices into closed_surface.vertices) the mesh must conform to,
// e.g. a membrane's mid-surface, so that no tetrahedron crosses them; they are not part of the closedness check,
// but of the self-intersection check.
TetMeshResult tetrahedralize_surface(const TriMesh& closed_surface, const std::vector<RegionSeed>& regions,
                                     const TetMeshOptions& options = {},
                                     const std::vector<std::array<std::int32_t, 3>>& interior_triangles = {});

}  // namespace ivorybill::fem
