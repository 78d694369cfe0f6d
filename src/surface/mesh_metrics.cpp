#include "surface/mesh_metrics.h"

#include <algorithm>
#include <numeric>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include "surface/components.h"

namespace ivorybill::surface {
namespace {

bool degenerate(const std::array<std::int32_t, 3>& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

// (area, signed volume); volumes relative to the first vertex so that a mesh far from the origin keeps its
// digits (the divergence theorem holds for any reference point on a closed surface).
std::pair<double, double> area_and_volume(const TriMesh& mesh) {
  if (mesh.triangles.empty()) return {0.0, 0.0};
  const glm::dvec3 ref = mesh.vertices[mesh.triangles[0][0]];
  using Sums = std::pair<double, double>;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 1 << 14), Sums{0.0, 0.0},
      [&](const tbb::blocked_range<std::size_t>& r, Sums s) {
        for (std::size_t f = r.begin(); f != r.end(); ++f) {
          const auto& t = mesh.triangles[f];
          const glm::dvec3 a = mesh.vertices[t[0]] - ref, b = mesh.vertices[t[1]] - ref, c = mesh.vertices[t[2]] - ref;
          s.first += 0.5 * glm::length(glm::cross(b - a, c - a));
          s.second += glm::dot(a, glm::cross(b, c)) / 6.0;
        }
        return s;
      },
      [](Sums x, Sums y) { return Sums{x.first + y.first, x.second + y.second}; });
}

}  // namespace

double mesh_area_mm2(const TriMesh& mesh) { return area_and_volume(mesh).first; }
double mesh_signed_volume_mm3(const TriMesh& mesh) { return area_and_volume(mesh).second; }

nlohmann::json MeshMetrics::to_json() const {
  return {{"triangles", triangles},
          {"vertices", vertices},
          {"edges", edges},
          {"area_mm2", area_mm2},
          {"enclosed_volume_mm3", enclosed_volume_mm3},
          {"closed", closed},
          {"edge_manifold", edge_manifold},
          {"vertex_manifold", vertex_manifold},
          {"consistently_oriented", consistently_oriented},
          {"euler_characteristic", euler_characteristic},
          {"components", components},
          {"boundary_edges", boundary_edges},
          {"non_manifold_edges", non_manifold_edges},
          {"non_manifold_vertices", non_manifold_vertices},
          {"degenerate_triangles", degenerate_triangles}};
}

MeshMetrics compute_mesh_metrics(const TriMesh& mesh) {
  MeshMetrics m;
  const std::size_t nf = mesh.triangles.size(), nv = mesh.vertices.size();
  m.triangles = static_cast<std::int64_t>(nf);
  std::tie(m.area_mm2, m.enclosed_volume_mm3) = area_and_volume(mesh);

  // Half-edges as sortable keys: (min << 32 | max) << 1 | direction. Vertex ids are < 2^31, so 63 bits.
  std::vector<std::uint64_t> keys;
  keys.reserve(3 * nf);
  std::vector<char> referenced(nv, 0);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) referenced[t[k]] = 1;
    if (degenerate(t)) {
      ++m.degenerate_triangles;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = static_cast<std::uint32_t>(t[k]), b = static_cast<std::uint32_t>(t[(k + 1) % 3]);
      keys.push_back(a < b ? ((a << 32 | b) << 1) : ((b << 32 | a) << 1 | 1u));
    }
  }
  m.vertices = std::count(referenced.begin(), referenced.end(), 1);
  tbb::parallel_sort(keys.begin(), keys.end());
  bool oriented = true;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && (keys[j] >> 1) == (keys[i] >> 1)) ++j;
    const std::size_t count = j - i;
    ++m.edges;
    if (count == 1) ++m.boundary_edges;
    if (count > 2) ++m.non_manifold_edges;
    // Sorted, so one forward (bit 0) and one backward (bit 1) half-edge differ in their last bit.
    if (count == 2 && (keys[i] & 1u) == (keys[i + 1] & 1u)) oriented = false;
    i = j;
  }
  m.closed = m.boundary_edges == 0;
  m.edge_manifold = m.non_manifold_edges == 0;
  m.consistently_oriented = oriented && m.edge_manifold;
  m.euler_characteristic = m.vertices - m.edges + m.triangles;
  m.components = static_cast<std::int64_t>(label_components(mesh).components.size());

  // Vertex manifoldness: the link of a vertex (the opposite edges of its triangles) must be one connected
  // path or cycle; two or more pieces mean a pinch point where separate fans meet.
  std::vector<std::int32_t> start(nv + 1, 0);
  for (const auto& t : mesh.triangles)
    if (!degenerate(t))
      for (int k = 0; k < 3; ++k) ++start[t[k] + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::int32_t> incident(start[nv]);
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      if (!degenerate(mesh.triangles[f]))
        for (int k = 0; k < 3; ++k) incident[fill[mesh.triangles[f][k]]++] = static_cast<std::int32_t>(f);
  }
  struct Scratch {
    std::vector<std::int32_t> ids, parent;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::combinable<std::int64_t> pinched([] { return std::int64_t{0}; });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    Scratch& s = scratch.local();
    std::int64_t local = 0;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const std::int32_t b = start[v], e = start[v + 1];
      if (e - b <= 1) continue;
      s.ids.clear();
      for (std::int32_t i = b; i < e; ++i)
        for (std::int32_t w : mesh.triangles[incident[i]])
          if (w != static_cast<std::int32_t>(v)) s.ids.push_back(w);
      std::sort(s.ids.begin(), s.ids.end());
      s.ids.erase(std::unique(s.ids.begin(), s.ids.end()), s.ids.end());
      s.parent.resize(s.ids.size());
      std::iota(s.parent.begin(), s.parent.end(), 0);
      auto find = [&](std::int32_t x) {
        while (s.parent[x] != x) x = s.parent[x] = s.parent[s.parent[x]];
        return x;
      };
      auto local_id = [&](std::int32_t w) {
        return static_cast<std::int32_t>(std::lower_bound(s.ids.begin(), s.ids.end(), w) - s.ids.begin());
      };
      std::size_t pieces = s.ids.size();
      for (std::int32_t i = b; i < e; ++i) {
        const auto& t = mesh.triangles[incident[i]];
        std::int32_t other[2], n = 0;
        for (std::int32_t w : t)
          if (w != static_cast<std::int32_t>(v)) other[n++] = w;
        const std::int32_t x = find(local_id(other[0])), y = find(local_id(other[1]));
        if (x != y) {
          s.parent[std::max(x, y)] = std::min(x, y);
          --pieces;
        }
      }
      if (pieces > 1) ++local;
    }
    pinched.local() += local;
  });
  m.non_manifold_vertices = pinched.combine(std::plus<>());
  m.vertex_manifold = m.edge_manifold && m.non_manifold_vertices == 0;
  return m;
}

}  // namespace ivorybill::surface
