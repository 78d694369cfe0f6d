#include "surface/mirror_mesh.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::surface {

TriMesh reflect_mesh(const TriMesh& mesh, const Plane& plane) {
  TriMesh m;
  m.vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) m.vertices.push_back(plane.reflect(v));
  m.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) m.triangles.push_back({t[0], t[2], t[1]});  // a reflection flips handedness
  return m;
}

TriMesh mirror_half(const TriMesh& mesh, const Plane& plane_in, KeepSide keep, const MirrorHalfOptions& options) {
  if (mesh.empty()) throw InvalidInputError("mirror: the mesh has no triangles");
  if (const std::string problem = vertex_index_problem(mesh); !problem.empty())
    throw InvalidInputError("mirror: " + problem);
  if (!(options.snap_mm >= 0.0)) throw ConfigError(fmt::format("mirror: snap_mm {} must be >= 0", options.snap_mm));
  const double nl = glm::length(plane_in.normal);
  if (!(nl > 0.0) || !std::isfinite(nl)) throw InvalidInputError("mirror: the plane normal is zero or not finite");
  Plane plane{plane_in.normal / nl, plane_in.point};
  if (keep == KeepSide::negative) plane = plane.flipped();  // from here on the kept side is positive

  const std::size_t nv = mesh.vertices.size();
  std::vector<double> d(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    d[v] = plane.signed_distance(mesh.vertices[v]);
    if (std::abs(d[v]) <= options.snap_mm) d[v] = 0.0;
  }

  TriMesh out;
  std::vector<char> on_plane;
  std::vector<std::int32_t> vertex_index(nv, -1);
  auto kept_vertex = [&](std::int32_t v) {
    if (vertex_index[v] < 0) {
      vertex_index[v] = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(d[v] == 0.0 ? plane.project(mesh.vertices[v]) : mesh.vertices[v]);
      on_plane.push_back(d[v] == 0.0);
    }
    return vertex_index[v];
  };
  // One cut vertex per crossing edge, shared by the two triangles of the edge.
  std::unordered_map<std::uint64_t, std::int32_t> cut_index;
  auto cut_vertex = [&](std::int32_t i, std::int32_t j) {
    const std::uint64_t key = i < j ? (std::uint64_t(std::uint32_t(i)) << 32) | std::uint32_t(j)
                                    : (std::uint64_t(std::uint32_t(j)) << 32) | std::uint32_t(i);
    auto [it, inserted] = cut_index.try_emplace(key, static_cast<std::int32_t>(out.vertices.size()));
    if (inserted) {
      // Interpolate from the lower index so both triangles of the edge compute the same point.
      const std::int32_t a = std::min(i, j), b = std::max(i, j);
      const double t = d[a] / (d[a] - d[b]);
      out.vertices.push_back(plane.project(mesh.vertices[a] + t * (mesh.vertices[b] - mesh.vertices[a])));
      on_plane.push_back(1);
    }
    return it->second;
  };

  for (const auto& tri : mesh.triangles) {
    if (d[tri[0]] <= 0.0 && d[tri[1]] <= 0.0 && d[tri[2]] <= 0.0) continue;  // nothing strictly on the kept side
    // Sutherland-Hodgman against d >= 0: at most four corners.
    std::int32_t poly[4];
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      const std::int32_t i = tri[k], j = tri[(k + 1) % 3];
      if (d[i] >= 0.0) poly[n++] = kept_vertex(i);
      if ((d[i] > 0.0 && d[j] < 0.0) || (d[i] < 0.0 && d[j] > 0.0)) poly[n++] = cut_vertex(i, j);
    }
    for (int k = 1; k + 1 < n; ++k) out.triangles.push_back({poly[0], poly[k], poly[k + 1]});
  }
  if (out.triangles.empty()) throw InvalidInputError("mirror: no part of the mesh lies on the side to keep");

  // The mirror image: on-plane vertices are shared (the weld), the others reflected; triangles reversed.
  const std::size_t half_vertices = out.vertices.size(), half_triangles = out.triangles.size();
  std::vector<std::int32_t> mirror_index(half_vertices);
  for (std::size_t v = 0; v < half_vertices; ++v) {
    if (on_plane[v]) {
      mirror_index[v] = static_cast<std::int32_t>(v);
    } else {
      mirror_index[v] = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(plane.reflect(out.vertices[v]));
    }
  }
  out.triangles.reserve(2 * half_triangles);
  for (std::size_t f = 0; f < half_triangles; ++f) {
    const auto t = out.triangles[f];
    out.triangles.push_back({mirror_index[t[0]], mirror_index[t[2]], mirror_index[t[1]]});
  }
  return out;
}

}  // namespace ivorybill::surface
