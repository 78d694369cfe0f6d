// Metrics of a triangle mesh (mm, LPS) for metrics.json: size, area, enclosed volume and topology.
#pragma once

#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct MeshMetrics {
  std::int64_t triangles = 0;
  std::int64_t vertices = 0;  // vertices referenced by a triangle (unreferenced ones are not counted)
  std::int64_t edges = 0;     // distinct undirected edges
  double area_mm2 = 0.0;
  // Signed, by the divergence theorem: positive for outward (CCW from outside) orientation; an inner
  // cavity surface counts negative. Meaningful only when closed.
  double enclosed_volume_mm3 = 0.0;
  bool closed = false;                  // no boundary edges
  bool edge_manifold = false;           // every edge has one or two triangles
  bool vertex_manifold = false;         // the triangles around every vertex form one fan (no pinch points)
  bool consistently_oriented = false;  // every two-triangle edge is traversed once in each direction
  std::int64_t euler_characteristic = 0;  // V - E + F; 2 per closed genus-0 component
  std::int64_t components = 0;            // connected through shared vertices
  std::int64_t boundary_edges = 0;        // edges with one triangle
  std::int64_t non_manifold_edges = 0;    // edges with three or more triangles
  std::int64_t non_manifold_vertices = 0;
  std::int64_t degenerate_triangles = 0;  // a repeated vertex index

  nlohmann::json to_json() const;
};

MeshMetrics compute_mesh_metrics(const TriMesh& mesh);

// Area (mm^2) and signed enclosed volume (mm^3) only, without the topology work.
double mesh_area_mm2(const TriMesh& mesh);
double mesh_signed_volume_mm3(const TriMesh& mesh);

}  // namespace ivorybill::surface
