#include "surface/mesh_distance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"

namespace ivorybill::surface {
namespace {

using glm::dvec3;
constexpr int leaf_size = 4;

double box_distance2(const dvec3& lo, const dvec3& hi, const dvec3& p) {
  const dvec3 d = glm::max(glm::max(lo - p, dvec3(0.0)), p - hi);
  return glm::dot(d, d);
}

dvec3 closest_on_segment(const dvec3& p, const dvec3& a, const dvec3& b) {
  const dvec3 ab = b - a;
  const double l2 = glm::dot(ab, ab);
  const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

// Closest point on triangle abc by Voronoi regions (Ericson, Real-Time Collision Detection, 5.1.5).
// feature: 0 face, 1..3 vertex a/b/c, 4..6 edge ab/bc/ca.
dvec3 closest_on_triangle(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c, int& feature) {
  const dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return feature = 1, a;
  const dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return feature = 2, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return feature = 4, a + (d1 / (d1 - d3)) * ab;
  const dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return feature = 3, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return feature = 6, a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return feature = 5, b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double sum = va + vb + vc;
  if (!(sum > 0.0) || !std::isfinite(sum)) {
    // Degenerate (zero-area) triangle: the nearest of its three edges.
    const dvec3 q[3] = {closest_on_segment(p, a, b), closest_on_segment(p, b, c), closest_on_segment(p, c, a)};
    int best = 0;
    for (int k = 1; k < 3; ++k)
      if (glm::dot(p - q[k], p - q[k]) < glm::dot(p - q[best], p - q[best])) best = k;
    feature = 4 + best;
    return q[best];
  }
  feature = 0;
  return a + ab * (vb / sum) + ac * (vc / sum);
}

double corner_angle(const dvec3& at, const dvec3& u, const dvec3& v) {
  const dvec3 e1 = u - at, e2 = v - at;
  const double l = glm::length(e1) * glm::length(e2);
  if (!(l > 0.0)) return 0.0;
  return std::acos(std::clamp(glm::dot(e1, e2) / l, -1.0, 1.0));
}

}  // namespace

MeshDistanceField::MeshDistanceField(const TriMesh& mesh) {
  if (mesh.empty()) throw InvalidInputError("mesh distance: the target mesh has no triangles");
  if (const std::string problem = vertex_index_problem(mesh); !problem.empty())
    throw InvalidInputError("mesh distance: " + problem);
  const std::size_t nf = mesh.triangles.size(), nv = mesh.vertices.size();
  triangles_ = mesh.triangles;

  // Pseudo-normals: faces, angle-weighted vertex sums, and edge sums of the two adjacent faces.
  face_normal_.resize(nf);
  vertex_normal_.assign(nv, dvec3(0.0));
  edge_normal_.assign(nf, {dvec3(0.0), dvec3(0.0), dvec3(0.0)});
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    const dvec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const dvec3 n = glm::cross(b - a, c - a);
    const double l = glm::length(n);
    face_normal_[f] = l > 0.0 ? n / l : dvec3(0.0);
    vertex_normal_[t[0]] += corner_angle(a, b, c) * face_normal_[f];
    vertex_normal_[t[1]] += corner_angle(b, c, a) * face_normal_[f];
    vertex_normal_[t[2]] += corner_angle(c, a, b) * face_normal_[f];
  }
  struct EdgeUse {
    std::uint64_t key;
    std::int32_t face;
    int edge;
  };
  std::vector<EdgeUse> uses;
  uses.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int e = 0; e < 3; ++e) {
      std::uint64_t i = static_cast<std::uint32_t>(mesh.triangles[f][e]),
                    j = static_cast<std::uint32_t>(mesh.triangles[f][(e + 1) % 3]);
      if (i > j) std::swap(i, j);
      uses.push_back({(i << 32) | j, static_cast<std::int32_t>(f), e});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) { return x.key < y.key; });
  closed_ = true;
  for (std::size_t s = 0; s < uses.size();) {
    std::size_t e = s;
    dvec3 sum(0.0);
    while (e < uses.size() && uses[e].key == uses[s].key) sum += face_normal_[uses[e++].face];
    if (e - s != 2) closed_ = false;
    for (std::size_t k = s; k < e; ++k) edge_normal_[uses[k].face][uses[k].edge] = sum;
    s = e;
  }

  std::vector<dvec3> centroid(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    centroid[f] = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
  }
  std::vector<std::int32_t> order(nf);
  std::iota(order.begin(), order.end(), 0);
  nodes_.reserve(4 * nf / leaf_size + 2);
  tris_.reserve(nf);
  nodes_.emplace_back();
  build(order, centroid, 0, static_cast<std::int32_t>(nf), mesh);
}

// Builds the tree over order[begin, end) into nodes_[0] (allocated by the caller), depth first with an explicit
// stack: inner nodes split at the median centroid along the longest centroid extent; leaves copy their
// triangles into tris_ in leaf order, so a query reads them contiguously. Returns the root index.
std::int32_t MeshDistanceField::build(std::vector<std::int32_t>& order, const std::vector<dvec3>& centroid,
                                      std::int32_t begin, std::int32_t end, const TriMesh& mesh) {
  struct Task {
    std::int32_t node, begin, end;
  };
  std::vector<Task> todo{{0, begin, end}};
  while (!todo.empty()) {
    const Task task = todo.back();
    todo.pop_back();
    dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    dvec3 clo = lo, chi = hi;
    for (std::int32_t i = task.begin; i < task.end; ++i) {
      const auto& t = mesh.triangles[order[i]];
      for (int k = 0; k < 3; ++k) lo = glm::min(lo, mesh.vertices[t[k]]), hi = glm::max(hi, mesh.vertices[t[k]]);
      clo = glm::min(clo, centroid[order[i]]), chi = glm::max(chi, centroid[order[i]]);
    }
    nodes_[task.node].lo = lo;
    nodes_[task.node].hi = hi;
    const dvec3 extent = chi - clo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    if (task.end - task.begin <= leaf_size || !(extent[axis] > 0.0)) {
      nodes_[task.node].first = static_cast<std::int32_t>(tris_.size());
      nodes_[task.node].count = task.end - task.begin;
      for (std::int32_t i = task.begin; i < task.end; ++i) {
        const auto& t = mesh.triangles[order[i]];
        tris_.push_back({mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]], order[i]});
      }
      continue;
    }
    const std::int32_t mid = task.begin + (task.end - task.begin) / 2;
    std::nth_element(order.begin() + task.begin, order.begin() + mid, order.begin() + task.end,
                     [&](std::int32_t x, std::int32_t y) { return centroid[x][axis] < centroid[y][axis]; });
    const auto left = static_cast<std::int32_t>(nodes_.size());
    nodes_.emplace_back();
    nodes_.emplace_back();
    nodes_[task.node].first = left;
    nodes_[task.node].count = 0;
    todo.push_back({left + 1, mid, task.end});
    todo.push_back({left, task.begin, mid});
  }
  return 0;
}

MeshDistanceField::Closest MeshDistanceField::closest_with_feature(const dvec3& p, int& feature, double bound2) const {
  Closest best;
  double best2 = bound2;
  std::int32_t stack[96];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& n = nodes_[stack[--sp]];
    if (box_distance2(n.lo, n.hi, p) >= best2) continue;
    if (n.count > 0) {
      for (std::int32_t i = n.first; i < n.first + n.count; ++i) {
        const LeafTriangle& t = tris_[i];
        int f = 0;
        const dvec3 q = closest_on_triangle(p, t.a, t.b, t.c, f);
        const double d2 = glm::dot(p - q, p - q);
        if (d2 < best2) best2 = d2, best.point = q, best.triangle = t.id, feature = f;
      }
      continue;
    }
    const double dl = box_distance2(nodes_[n.first].lo, nodes_[n.first].hi, p);
    const double dr = box_distance2(nodes_[n.first + 1].lo, nodes_[n.first + 1].hi, p);
    // Nearer child last, so it is popped first and tightens the bound for the other.
    if (dl <= dr) {
      if (dr < best2) stack[sp++] = n.first + 1;
      if (dl < best2) stack[sp++] = n.first;
    } else {
      if (dl < best2) stack[sp++] = n.first;
      if (dr < best2) stack[sp++] = n.first + 1;
    }
  }
  best.distance_mm = std::sqrt(best2);
  return best;
}

MeshDistanceField::Closest MeshDistanceField::closest(const dvec3& p) const {
  int feature = 0;
  return closest_with_feature(p, feature);
}

MeshDistanceField::Closest MeshDistanceField::closest_within(const dvec3& p, double max_distance_mm) const {
  int feature = 0;
  return closest_with_feature(p, feature, max_distance_mm * max_distance_mm);
}

double MeshDistanceField::signed_distance(const dvec3& p) const {
  if (!closed_)
    throw InvalidInputError(
        "mesh distance: a signed distance needs a closed target mesh (every edge in two triangles)");
  int feature = 0;
  const Closest c = closest_with_feature(p, feature);
  dvec3 n;
  if (feature == 0)
    n = face_normal_[c.triangle];
  else if (feature <= 3)
    n = vertex_normal_[triangles_[c.triangle][feature - 1]];
  else
    n = edge_normal_[c.triangle][feature - 4];
  return glm::dot(p - c.point, n) < 0.0 ? -c.distance_mm : c.distance_mm;
}

nlohmann::json MeshDistanceResult::to_json() const {
  nlohmann::json j = summary.to_json();
  j["signed"] = is_signed;
  if (is_signed) {
    j["signed_mean_mm"] = signed_mean_mm;
    j["min_signed_mm"] = min_mm;
    j["max_signed_mm"] = max_signed_mm;
  }
  return j;
}

MeshDistanceResult mesh_distance(const TriMesh& a, const MeshDistanceField& b, const MeshDistanceOptions& options,
                                 const ProgressCallback& progress) {
  if (a.empty()) throw InvalidInputError("mesh distance: the source mesh has no triangles");
  if (options.signed_distance && !b.closed())
    throw InvalidInputError("mesh distance: signed distances need a closed target mesh (every edge in two triangles)");
  report_progress(progress, "mesh distance", 0.0);
  MeshDistanceResult r;
  r.is_signed = options.signed_distance;
  r.vertex_distance_mm.resize(a.vertices.size());
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, a.vertices.size(), 512), [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t v = range.begin(); v != range.end(); ++v)
          r.vertex_distance_mm[v] =
              options.signed_distance ? b.signed_distance(a.vertices[v]) : b.unsigned_distance(a.vertices[v]);
      });
  report_progress(progress, "mesh distance", 0.4);
  r.summary = distance_to_sdf(
      a, [&](const dvec3& p) { return b.unsigned_distance(p); }, options.voxel_size_mm, options.samples_per_triangle);
  // Vertex extremes and the area-weighted signed mean (a third of each triangle's area to each corner).
  std::vector<double> weight(a.vertices.size(), 0.0);
  for (const auto& t : a.triangles) {
    const double area =
        0.5 * glm::length(glm::cross(a.vertices[t[1]] - a.vertices[t[0]], a.vertices[t[2]] - a.vertices[t[0]]));
    for (int k = 0; k < 3; ++k) weight[t[k]] += area / 3.0;
  }
  double ws = 0.0, wd = 0.0;
  r.min_mm = std::numeric_limits<double>::infinity();
  r.max_signed_mm = -std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < weight.size(); ++v) {
    if (!(weight[v] > 0.0)) continue;
    ws += weight[v], wd += weight[v] * r.vertex_distance_mm[v];
    r.min_mm = std::min(r.min_mm, r.vertex_distance_mm[v]);
    r.max_signed_mm = std::max(r.max_signed_mm, r.vertex_distance_mm[v]);
  }
  r.signed_mean_mm = ws > 0.0 ? wd / ws : 0.0;
  if (!std::isfinite(r.min_mm)) r.min_mm = r.max_signed_mm = 0.0;
  report_progress(progress, "mesh distance", 1.0);
  return r;
}

MeshDistanceResult mesh_distance(const TriMesh& a, const TriMesh& b, const MeshDistanceOptions& options,
                                 const ProgressCallback& progress) {
  if (a.empty()) throw InvalidInputError("mesh distance: the source mesh has no triangles");
  const MeshDistanceField field(b);
  return mesh_distance(a, field, options, progress);
}

nlohmann::json SymmetricMeshDistance::to_json() const {
  return {{"a_to_b", a_to_b.to_json()},
          {"b_to_a", b_to_a.to_json()},
          {"hausdorff_mm", hausdorff_mm},
          {"hausdorff_voxels", hausdorff_mm / voxel_size_mm},
          {"mean_mm", mean_mm},
          {"p95_mm", p95_mm},
          {"voxel_size_mm", voxel_size_mm}};
}

SymmetricMeshDistance symmetric_mesh_distance(const TriMesh& a, const TriMesh& b, const MeshDistanceOptions& options,
                                              const ProgressCallback& progress) {
  if (a.empty() || b.empty()) throw InvalidInputError("mesh distance: a mesh has no triangles");
  SymmetricMeshDistance s;
  s.a_to_b = mesh_distance(a, b, options, sub_progress(progress, 0.0, 0.5));
  s.b_to_a = mesh_distance(b, a, options, sub_progress(progress, 0.5, 1.0));
  s.voxel_size_mm = options.voxel_size_mm;
  s.hausdorff_mm = std::max(s.a_to_b.summary.max_mm, s.b_to_a.summary.max_mm);
  s.mean_mm = 0.5 * (s.a_to_b.summary.mean_mm + s.b_to_a.summary.mean_mm);
  s.p95_mm = std::max(s.a_to_b.summary.p95_mm, s.b_to_a.summary.p95_mm);
  return s;
}

}  // namespace ivorybill::surface
