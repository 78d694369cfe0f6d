#include "surface/components.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/union_find.h"

namespace ivorybill::surface {

ComponentLabels label_components(const TriMesh& mesh) {
  volume::UnionFind uf(mesh.vertices.size());
  for (const auto& t : mesh.triangles) {
    uf.unite(static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]));
    uf.unite(static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[2]));
  }
  std::vector<std::int32_t> root_id(mesh.vertices.size(), -1);
  ComponentLabels labels;
  labels.triangle_component.resize(mesh.triangles.size());
  std::vector<MeshComponent> comps;
  std::vector<glm::dvec3> reference;  // a vertex per component: volumes relative to it lose fewer digits
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    const auto r = static_cast<std::int32_t>(uf.find(static_cast<std::uint32_t>(t[0])));
    if (root_id[r] < 0) {
      root_id[r] = static_cast<std::int32_t>(comps.size());
      comps.emplace_back();
      reference.push_back(mesh.vertices[t[0]]);
    }
    const std::int32_t c = root_id[r];
    labels.triangle_component[f] = c;
    const glm::dvec3 a = mesh.vertices[t[0]] - reference[c], b = mesh.vertices[t[1]] - reference[c],
                     d = mesh.vertices[t[2]] - reference[c];
    comps[c].triangles += 1;
    comps[c].area_mm2 += 0.5 * glm::length(glm::cross(b - a, d - a));
    comps[c].enclosed_volume_mm3 += glm::dot(a, glm::cross(b, d)) / 6.0;
  }
  std::vector<char> seen(mesh.vertices.size(), 0);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (std::int32_t v : mesh.triangles[f])
      if (!seen[v]) {
        seen[v] = 1;
        comps[labels.triangle_component[f]].vertices += 1;
      }
  // Largest |volume| first, then most triangles: component 0 is the main body.
  std::vector<std::int32_t> order(comps.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    const double va = std::abs(comps[a].enclosed_volume_mm3), vb = std::abs(comps[b].enclosed_volume_mm3);
    return va != vb ? va > vb : comps[a].triangles > comps[b].triangles;
  });
  std::vector<std::int32_t> new_id(comps.size());
  for (std::size_t i = 0; i < order.size(); ++i) new_id[order[i]] = static_cast<std::int32_t>(i);
  labels.components.resize(comps.size());
  for (std::size_t c = 0; c < comps.size(); ++c) labels.components[new_id[c]] = comps[c];
  for (auto& c : labels.triangle_component) c = new_id[c];
  return labels;
}

namespace {

// Appends triangle f of `mesh` to `out`, its vertices renumbered in first-use order through `remap` (-1: not yet
// in `out`).
void append_triangle(const TriMesh& mesh, std::size_t f, std::vector<std::int32_t>& remap, TriMesh& out) {
  std::array<std::int32_t, 3> t;
  for (int k = 0; k < 3; ++k) {
    std::int32_t& r = remap[mesh.triangles[f][k]];
    if (r < 0) {
      r = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[mesh.triangles[f][k]]);
    }
    t[k] = r;
  }
  out.triangles.push_back(t);
}

// The triangles whose component is selected, vertices renumbered compactly in first-use order.
TriMesh extract(const TriMesh& mesh, const std::vector<std::int32_t>& triangle_component,
                const std::vector<char>& selected) {
  TriMesh out;
  std::vector<std::int32_t> remap(mesh.vertices.size(), -1);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    if (selected[triangle_component[f]]) append_triangle(mesh, f, remap, out);
  return out;
}

}  // namespace

std::vector<TriMesh> split_components(const TriMesh& mesh) {
  const ComponentLabels labels = label_components(mesh);
  // One pass per component would be quadratic for a noisy skeleton with thousands of specks; bucket first.
  std::vector<std::vector<std::size_t>> triangles_of(labels.components.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) triangles_of[labels.triangle_component[f]].push_back(f);
  std::vector<TriMesh> parts(labels.components.size());
  std::vector<std::int32_t> remap(mesh.vertices.size(), -1);
  for (std::size_t c = 0; c < parts.size(); ++c) {
    TriMesh& out = parts[c];
    out.triangles.reserve(triangles_of[c].size());
    for (std::size_t f : triangles_of[c]) append_triangle(mesh, f, remap, out);
    // Components share no vertices, so remap entries of this one are never read again by another.
  }
  return parts;
}

std::string ComponentFilter::validate() const {
  if (!(min_volume_mm3 >= 0.0)) return fmt::format("min_volume_mm3 is {}; must be >= 0", min_volume_mm3);
  if (min_triangles < 0) return fmt::format("min_triangles is {}; must be >= 0", min_triangles);
  if (keep_largest < 0) return fmt::format("keep_largest is {}; must be >= 0 (0 = no limit)", keep_largest);
  return {};
}

nlohmann::json ComponentFilterResult::to_json() const {
  return {{"components_before", components_before},
          {"components_kept", components_kept},
          {"dropped_volume_mm3", dropped_volume_mm3}};
}

ComponentFilterResult filter_components(const TriMesh& mesh, const ComponentFilter& filter) {
  if (const std::string problem = filter.validate(); !problem.empty())
    throw ConfigError("component filter: " + problem);
  const ComponentLabels labels = label_components(mesh);
  ComponentFilterResult result;
  result.components_before = static_cast<std::int64_t>(labels.components.size());
  std::vector<char> keep(labels.components.size(), 0);
  std::int64_t kept = 0;
  for (std::size_t c = 0; c < labels.components.size(); ++c) {  // largest |volume| first
    const MeshComponent& m = labels.components[c];
    bool ok = !(filter.drop_negative_volume && m.enclosed_volume_mm3 < 0.0) &&
              std::abs(m.enclosed_volume_mm3) >= filter.min_volume_mm3 && m.triangles >= filter.min_triangles &&
              (filter.keep_largest == 0 || kept < filter.keep_largest);
    keep[c] = ok;
    if (ok)
      ++kept;
    else
      result.dropped_volume_mm3 += std::abs(m.enclosed_volume_mm3);
  }
  result.components_kept = kept;
  if (kept == 0)
    throw InvalidInputError(fmt::format(
        "component filter (drop negative volume: {}, min volume {} mm³, min triangles {}) drops all {} components",
        filter.drop_negative_volume, filter.min_volume_mm3, filter.min_triangles, labels.components.size()));
  result.mesh = extract(mesh, labels.triangle_component, keep);
  return result;
}

}  // namespace ivorybill::surface
