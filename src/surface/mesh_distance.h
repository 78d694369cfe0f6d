// Distance from one triangle mesh to the surface of another (mm, LPS): closest points on B's triangles
// through a bounding-volume hierarchy, optionally signed (negative inside B) with angle-weighted
// pseudo-normals (Baerentzen & Aanaes 2005, "Signed distance computation using the angle weighted
// pseudonormal", IEEE TVCG 11(3)), per-vertex values and area-weighted summaries.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "core/tri_mesh.h"
#include "surface/surface_distance.h"

namespace ivorybill::surface {

// B as a distance field: built once (O(F log F)), then queried concurrently (all queries are const and
// thread-safe). Holds its own copy of the geometry, so the mesh may go away after construction.
class MeshDistanceField {
 public:
  // InvalidInputError when the mesh has no triangles or a vertex index is out of range.
  explicit MeshDistanceField(const TriMesh& mesh);

  struct Closest {
    glm::dvec3 point{0.0};     // closest point on the surface, mm LPS
    double distance_mm = 0.0;  // unsigned
    std::int32_t triangle = -1;
  };
  Closest closest(const glm::dvec3& p) const;
  // The closest point when it lies within max_distance_mm (a bounded search, much faster far from the
  // surface); otherwise triangle -1 and distance_mm = max_distance_mm.
  Closest closest_within(const glm::dvec3& p, double max_distance_mm) const;
  double unsigned_distance(const glm::dvec3& p) const { return closest(p).distance_mm; }
  // Negative inside. Meaningful only for a closed, consistently oriented mesh: InvalidInputError when
  // some edge does not have exactly two triangles (see closed()).
  double signed_distance(const glm::dvec3& p) const;

  bool closed() const { return closed_; }  // every edge has exactly two triangles
  glm::dvec3 face_normal(std::int32_t triangle) const { return face_normal_[triangle]; }  // unit (0 if degenerate)
  std::size_t triangle_count() const { return face_normal_.size(); }

 private:
  struct Node {
    glm::dvec3 lo, hi;
    std::int32_t first = 0;  // leaf: first slot in tris_; inner: index of the left child (right = left + 1)
    std::int32_t count = 0;  // leaf: number of triangles; inner: 0
  };
  struct LeafTriangle {
    glm::dvec3 a, b, c;
    std::int32_t id;
  };
  // Closest point and the feature it lies on: 0 face, 1..3 vertex a/b/c, 4..6 edge ab/bc/ca.
  Closest closest_with_feature(const glm::dvec3& p, int& feature,
                               double bound2 = std::numeric_limits<double>::infinity()) const;
  std::int32_t build(std::vector<std::int32_t>& order, const std::vector<glm::dvec3>& centroid, std::int32_t begin,
                     std::int32_t end, const TriMesh& mesh);

  std::vector<Node> nodes_;
  std::vector<LeafTriangle> tris_;
  std::vector<std::array<std::int32_t, 3>> triangles_;  // original indices, for pseudo-normals
  std::vector<glm::dvec3> face_normal_;
  std::vector<glm::dvec3> vertex_normal_;               // angle-weighted
  std::vector<std::array<glm::dvec3, 3>> edge_normal_;  // per triangle, edges ab, bc, ca: sum of both faces
  bool closed_ = false;
};

struct MeshDistanceOptions {
  bool signed_distance = false;  // negative inside B; B must be closed (InvalidInputError otherwise)
  double voxel_size_mm = 1.0;    // unit of the *_voxels figures (e.g. distance_voxel_size_mm of the scan)
  int samples_per_triangle = 3;  // interior samples per triangle of A for the summary, besides the vertices
};

struct MeshDistanceResult {
  std::vector<double> vertex_distance_mm;    // #V of A: distance of each vertex to B (signed when asked), mm
  SurfaceDistanceStats summary;              // of |distance|, area-weighted over A (distance_to_sdf)
  nlohmann::json to_json() const;            // the summary plus signed mean/min/max when signed
  double signed_mean_mm = 0.0;               // area-weighted mean of the signed vertex values (signed only)
  double min_mm = 0.0, max_signed_mm = 0.0;  // extremes of the vertex values
  bool is_signed = false;
};

// Distance from A's vertices (and, for the summary, A's surface samples) to B's surface.
// InvalidInputError on an empty mesh; ConfigError on a bad option (see distance_to_sdf).
MeshDistanceResult mesh_distance(const TriMesh& a, const MeshDistanceField& b, const MeshDistanceOptions& options = {},
                                 const ProgressCallback& progress = {});
MeshDistanceResult mesh_distance(const TriMesh& a, const TriMesh& b, const MeshDistanceOptions& options = {},
                                 const ProgressCallback& progress = {});

// Both directions and their Hausdorff-style combination. The maxima are taken over the samples (vertices
// and interior samples), so hausdorff_mm is a close lower bound of the true Hausdorff distance.
struct SymmetricMeshDistance {
  MeshDistanceResult a_to_b, b_to_a;
  double hausdorff_mm = 0.0;  // max of both maxima
  double mean_mm = 0.0;       // average of both area-weighted means
  double p95_mm = 0.0;        // max of both 95th percentiles
  double voxel_size_mm = 1.0;
  nlohmann::json to_json() const;
};
SymmetricMeshDistance symmetric_mesh_distance(const TriMesh& a, const TriMesh& b,
                                              const MeshDistanceOptions& options = {},
                                              const ProgressCallback& progress = {});

}  // namespace ivorybill::surface
