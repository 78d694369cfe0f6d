// Contour tiling; see contour_tiling.h for the method and its sources.
#include "surface/contour_tiling.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "core/error.h"
#include "surface/contour_caps.h"
#include "surface/contour_correspondence.h"
#include "surface/slice_contours.h"

namespace ivorybill::surface {
namespace {

using Triangle = std::array<std::int32_t, 3>;

struct Builder {
  const Volume& field;
  double iso;
  const ContourTilingOptions& options;
  ContourTilingResult& result;
  std::vector<glm::dvec3>& vertices;
  std::vector<Triangle>& triangles;

  // Vertex ids of every contour of a slice, appended to the mesh.
  std::vector<std::vector<std::int32_t>> add_vertices(const SliceContours& s) const {
    std::vector<std::vector<std::int32_t>> ids(s.contours.size());
    for (std::size_t c = 0; c < s.contours.size(); ++c) {
      for (const glm::dvec2& p : s.contours[c].points) {
        ids[c].push_back(static_cast<std::int32_t>(vertices.size()));
        vertices.push_back(field.geometry.index_to_physical({p.x, p.y, static_cast<double>(s.k)}));
      }
    }
    return ids;
  }

  double area(std::int32_t a, std::int32_t b, std::int32_t c) const {
    const glm::dvec3& pa = vertices[static_cast<std::size_t>(a)];
    return 0.5 * glm::length(glm::cross(vertices[static_cast<std::size_t>(b)] - pa, vertices[static_cast<std::size_t>(c)] - pa));
  }
  double distance2(std::int32_t a, std::int32_t b) const {
    const glm::dvec3 d = vertices[static_cast<std::size_t>(a)] - vertices[static_cast<std::size_t>(b)];
    return glm::dot(d, d);
  }

  // Christiansen–Sederberg composite: the contours (each in its own orientation) joined one at a time by a
  // there-and-back bridge between the closest pair of vertices (Prim order), giving one closed sequence.
  std::vector<std::int32_t> composite(const std::vector<const std::vector<std::int32_t>*>& parts) const {
    std::vector<std::int32_t> seq = *parts[0];
    std::vector<char> used(parts.size(), 0);
    used[0] = 1;
    for (std::size_t added = 1; added < parts.size(); ++added) {
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_part = 0, best_p = 0, best_q = 0;
      std::size_t remaining = 0;
      for (std::size_t c = 0; c < parts.size(); ++c)
        if (!used[c]) remaining += parts[c]->size();
      // Strided search on large composites: the closest pair only needs to be close, not exact.
      const double work = static_cast<double>(seq.size()) * static_cast<double>(remaining);
      const auto stride = static_cast<std::size_t>(std::max(1.0, std::ceil(std::sqrt(work / 4e5))));
      for (std::size_t c = 0; c < parts.size(); ++c) {
        if (used[c]) continue;
        const auto& part = *parts[c];
        for (std::size_t p = 0; p < seq.size(); p += stride)
          for (std::size_t q = 0; q < part.size(); q += stride) {
            const double d = distance2(seq[p], part[q]);
            if (d < best) {
              best = d;
              best_part = c;
              best_p = p;
              best_q = q;
            }
          }
      }
      const auto& part = *parts[best_part];
      used[best_part] = 1;
      std::vector<std::int32_t> insert;
      insert.reserve(part.size() + 2);
      for (std::size_t s = 0; s <= part.size(); ++s) insert.push_back(part[(best_q + s) % part.size()]);
      insert.push_back(seq[best_p]);
      seq.insert(seq.begin() + static_cast<std::ptrdiff_t>(best_p + 1), insert.begin(), insert.end());
      ++result.bridges;
    }
    return seq;
  }

  // Minimum-area tiling (Fuchs–Kedem–Uselton) between the cyclic sequences `lower` (slice k) and `upper`
  // (slice k+1), both with material on the left seen from +k. Path (0,0) -> (m,n) on the unrolled
  // sequences; a step in i adds (b_i, b_i+1, t_j), a step in j adds (b_i, t_j+1, t_j): outward CCW.
  void tile(const std::vector<std::int32_t>& lower, const std::vector<std::int32_t>& upper) const {
    const std::size_t m = lower.size(), n = upper.size();
    // Start at a close pair: nearest upper vertex to lower[0], then the nearest lower vertex to that.
    std::size_t j0 = 0, i0 = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j)
      if (double d = distance2(lower[0], upper[j]); d < best) best = d, j0 = j;
    best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < m; ++i)
      if (double d = distance2(lower[i], upper[j0]); d < best) best = d, i0 = i;
    auto b = [&](std::size_t i) { return lower[(i0 + i) % m]; };
    auto t = [&](std::size_t j) { return upper[(j0 + j) % n]; };

    // Band of allowed j per row i, from normalized arc length.
    std::vector<std::size_t> lo(m + 1, 0), hi(m + 1, n);
    const bool full = options.band_fraction >= 1.0 ||
                      static_cast<double>(m) * static_cast<double>(n) <= static_cast<double>(options.full_programme_max_cells);
    if (!full) {
      auto arc = [&](std::size_t count, auto&& at) {
        std::vector<double> s(count + 1, 0.0);
        for (std::size_t i = 1; i <= count; ++i) s[i] = s[i - 1] + std::sqrt(distance2(at(i - 1), at(i)));
        const double total = s[count] > 0.0 ? s[count] : 1.0;
        for (double& v : s) v /= total;
        return s;
      };
      const std::vector<double> sb = arc(m, b), st = arc(n, t);
      const double w = options.band_fraction;
      const auto pad = static_cast<std::size_t>(options.band_min_points);
      std::size_t a = 0, c = 0;
      for (std::size_t i = 0; i <= m; ++i) {
        while (a < n && st[a] < sb[i] - w) ++a;
        while (c < n && st[c + 1] <= sb[i] + w) ++c;
        lo[i] = a > pad ? a - pad : 0;
        hi[i] = std::min(n, std::max(c, a) + pad);
      }
      lo[0] = 0;
      hi[m] = n;
      for (std::size_t i = 1; i <= m; ++i) {
        hi[i] = std::max(hi[i], hi[i - 1]);
        lo[i] = std::min(lo[i], hi[i - 1]);  // (i, lo_i) reachable from row i-1
      }
    }
    std::vector<std::size_t> offset(m + 2, 0);
    for (std::size_t i = 0; i <= m; ++i) offset[i + 1] = offset[i] + (hi[i] - lo[i] + 1);
    std::vector<double> cost(offset[m + 1], std::numeric_limits<double>::infinity());
    std::vector<char> from_lower(offset[m + 1], 0);
    for (std::size_t i = 0; i <= m; ++i)
      for (std::size_t j = lo[i]; j <= hi[i]; ++j) {
        const std::size_t cell = offset[i] + (j - lo[i]);
        if (i == 0 && j == 0) {
          cost[cell] = 0.0;
          continue;
        }
        if (i > 0 && j >= lo[i - 1] && j <= hi[i - 1]) {
          const double c = cost[offset[i - 1] + (j - lo[i - 1])] + area(b(i - 1), b(i), t(j));
          if (c < cost[cell]) cost[cell] = c, from_lower[cell] = 1;
        }
        if (j > lo[i]) {
          const double c = cost[cell - 1] + area(b(i), t(j), t(j - 1));
          if (c < cost[cell]) cost[cell] = c, from_lower[cell] = 0;
        }
      }
    std::size_t i = m, j = n;
    while (i > 0 || j > 0) {
      if (from_lower[offset[i] + (j - lo[i])]) {
        triangles.push_back({b(i - 1), b(i), t(j)});
        --i;
      } else {
        triangles.push_back({b(i), t(j), t(j - 1)});
        --j;
      }
    }
  }

  // Where the field crosses the isovalue between slice k and its neighbour k + dk over the grid points
  // owned by `root`, as a fraction of the slice spacing (mean of the linear crossings; 0.5 without any).
  double cap_lift(const SliceContours& s, int root, int dk) const {
    const std::int64_t kn = s.k + dk;
    if (kn < 0 || kn >= field.geometry.dims[2]) return 0.5;
    const SliceContour& c = s.contours[static_cast<std::size_t>(root)];
    const std::int64_t nx = s.nx;
    double sum = 0.0;
    std::int64_t count = 0;
    for (auto j = static_cast<std::int64_t>(std::ceil(c.lo.y)); j <= static_cast<std::int64_t>(std::floor(c.hi.y)); ++j)
      for (auto i = static_cast<std::int64_t>(std::ceil(c.lo.x)); i <= static_cast<std::int64_t>(std::floor(c.hi.x)); ++i) {
        if (i < 0 || j < 0 || i >= nx || j >= s.ny || s.owner_at(i, j) != root) continue;
        const double a = field.at(i, j, s.k), bn = field.at(i, j, kn);
        if ((a >= iso) == (bn >= iso)) continue;
        sum += (a - iso) / (a - bn);
        ++count;
      }
    return std::clamp(count > 0 ? sum / static_cast<double>(count) : 0.5, 0.05, 0.95);
  }

  // End caps of the contours `which` of slice s, facing +k (dk = +1) or -k (dk = -1). A contour is a hole of
  // a cap when its nearest capped ancestor is of the other kind and is itself a cap's outer ring.
  void caps(const SliceContours& s, const std::vector<std::vector<std::int32_t>>& ids, const std::vector<int>& which,
            int dk) const {
    if (which.empty()) return;
    const std::size_t nc = s.contours.size();
    std::vector<char> capped(nc, 0);
    for (int c : which) capped[static_cast<std::size_t>(c)] = 1;
    std::vector<int> ancestor(nc, -1), root_state(nc, -1);  // root_state: -1 unknown, 1 root, 0 hole of ancestor
    for (int c : which) {
      int a = s.contours[static_cast<std::size_t>(c)].parent;
      while (a >= 0 && !capped[static_cast<std::size_t>(a)]) a = s.contours[static_cast<std::size_t>(a)].parent;
      ancestor[static_cast<std::size_t>(c)] = a;
    }
    std::vector<int> chain;
    auto is_root = [&](int c) {
      chain.clear();
      while (root_state[static_cast<std::size_t>(c)] < 0) {
        chain.push_back(c);
        const int a = ancestor[static_cast<std::size_t>(c)];
        if (a < 0) break;
        c = a;
      }
      // Resolve from the outermost unknown inwards.
      for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
        const int x = *it, a = ancestor[static_cast<std::size_t>(x)];
        const bool hole_of_a = a >= 0 && s.contours[static_cast<std::size_t>(a)].hole() != s.contours[static_cast<std::size_t>(x)].hole() &&
                               root_state[static_cast<std::size_t>(a)] == 1;
        root_state[static_cast<std::size_t>(x)] = hole_of_a ? 0 : 1;
      }
      return root_state[static_cast<std::size_t>(chain.empty() ? c : chain.front())] == 1;
    };
    std::vector<std::vector<int>> holes_of(nc);
    std::vector<int> roots;
    for (int c : which) {
      if (is_root(c))
        roots.push_back(c);
      else
        holes_of[static_cast<std::size_t>(ancestor[static_cast<std::size_t>(c)])].push_back(c);
    }
    for (int r : roots) {
      std::vector<int> ring_contours{r};
      ring_contours.insert(ring_contours.end(), holes_of[static_cast<std::size_t>(r)].begin(), holes_of[static_cast<std::size_t>(r)].end());
      std::vector<std::vector<glm::dvec2>> rings;
      std::vector<std::vector<std::int32_t>> ring_ids;
      const double lift = options.lift_caps ? cap_lift(s, r, dk) : 0.0;
      for (int c : ring_contours) {
        const auto& pts = s.contours[static_cast<std::size_t>(c)].points;
        const auto& orig = ids[static_cast<std::size_t>(c)];
        rings.push_back(pts);
        if (lift == 0.0) {
          ring_ids.push_back(orig);
          continue;
        }
        // Lifted copy and the wall between contour and copy (a one-to-one tiling).
        std::vector<std::int32_t> copy;
        const double z = static_cast<double>(s.k) + dk * lift;
        for (const glm::dvec2& p : pts) {
          copy.push_back(static_cast<std::int32_t>(vertices.size()));
          vertices.push_back(field.geometry.index_to_physical({p.x, p.y, z}));
        }
        const auto& lower = dk > 0 ? orig : copy;
        const auto& upper = dk > 0 ? copy : orig;
        const std::size_t n = pts.size();
        for (std::size_t i = 0; i < n; ++i) {
          const std::size_t i1 = (i + 1) % n;
          triangles.push_back({lower[i], lower[i1], upper[i]});
          triangles.push_back({lower[i1], upper[i1], upper[i]});
        }
        ring_ids.push_back(std::move(copy));
      }
      // Triangles come counter-clockwise in (i, j), i.e. facing +k for a counter-clockwise outer ring. A cap
      // facing +k keeps the winding of its outer ring's contour, one facing -k reverses it.
      const bool flip = s.contours[static_cast<std::size_t>(r)].hole() != (dk < 0);
      for (Triangle tri : detail::triangulate_polygon_with_holes(rings, ring_ids)) {
        if (flip) std::swap(tri[1], tri[2]);
        triangles.push_back(tri);
      }
      ++result.caps;
    }
  }
};

}  // namespace

std::string ContourTilingOptions::validate() const {
  if (max_contours_per_slice < 1 || max_contours_per_slice > 10000000)
    return fmt::format("max_contours_per_slice = {} must be in 1 … 10000000", max_contours_per_slice);
  if (!(band_fraction > 0.0 && band_fraction <= 1.0)) return fmt::format("band_fraction = {} must be in (0, 1]", band_fraction);
  if (band_min_points < 0) return fmt::format("band_min_points = {} must be >= 0", band_min_points);
  if (full_programme_max_cells < 0) return fmt::format("full_programme_max_cells = {} must be >= 0", full_programme_max_cells);
  if (smooth) {
    if (std::string e = smoothing.validate(); !e.empty()) return "smoothing: " + e;
  }
  return {};
}

nlohmann::json ContourTilingResult::to_json() const {
  return {{"slices", slices},     {"contours", contours},           {"holes", holes},
          {"tiled_groups", tiled_groups}, {"branchings", branchings}, {"bridges", bridges},
          {"caps", caps},         {"triangles", mesh.triangle_count()}, {"vertices", mesh.vertex_count()},
          {"seconds", seconds}};
}

ContourTilingResult contour_tiling(const Volume& field, double isovalue_hu, const ContourTilingOptions& options,
                                   const ProgressCallback& progress) {
  if (std::string e = options.validate(); !e.empty()) throw ConfigError("contour tiling: " + e);
  const auto t0 = std::chrono::steady_clock::now();
  const auto& dims = field.geometry.dims;
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0 || field.voxels.empty())
    throw InvalidInputError("contour tiling: the volume is empty");
  ContourTilingResult result;
  std::vector<glm::dvec3>& vertices = result.mesh.vertices;
  std::vector<Triangle>& triangles = result.mesh.triangles;
  const Builder builder{field, isovalue_hu, options, result, vertices, triangles};

  auto count = [&](const SliceContours& s) {
    if (!s.contours.empty()) ++result.slices;
    result.contours += static_cast<std::int64_t>(s.contours.size());
    for (const auto& c : s.contours) result.holes += c.hole();
  };
  auto all = [](const SliceContours& s) {
    std::vector<int> v(s.contours.size());
    for (std::size_t c = 0; c < v.size(); ++c) v[c] = static_cast<int>(c);
    return v;
  };

  SliceContours lower = extract_slice_contours(field, isovalue_hu, 0, options.max_contours_per_slice);
  std::vector<std::vector<std::int32_t>> lower_ids = builder.add_vertices(lower);
  count(lower);
  builder.caps(lower, lower_ids, all(lower), -1);
  for (std::int64_t k = 1; k < dims[2]; ++k) {
    report_progress(progress, "contour tiling", static_cast<double>(k) / static_cast<double>(dims[2]));
    SliceContours upper = extract_slice_contours(field, isovalue_hu, k, options.max_contours_per_slice);
    std::vector<std::vector<std::int32_t>> upper_ids = builder.add_vertices(upper);
    count(upper);
    const SlabCorrespondence corr = correspond_contours(lower, upper);
    std::vector<int> cap_up, cap_down;
    for (const ContourGroup& g : corr.groups) {
      if (g.upper.empty()) {
        cap_up.insert(cap_up.end(), g.lower.begin(), g.lower.end());
        continue;
      }
      if (g.lower.empty()) {
        cap_down.insert(cap_down.end(), g.upper.begin(), g.upper.end());
        continue;
      }
      std::vector<const std::vector<std::int32_t>*> lp, up;
      for (int c : g.lower) lp.push_back(&lower_ids[static_cast<std::size_t>(c)]);
      for (int c : g.upper) up.push_back(&upper_ids[static_cast<std::size_t>(c)]);
      builder.tile(lp.size() == 1 ? *lp[0] : builder.composite(lp), up.size() == 1 ? *up[0] : builder.composite(up));
      ++result.tiled_groups;
      result.branchings += g.branching();
    }
    builder.caps(lower, lower_ids, cap_up, +1);
    builder.caps(upper, upper_ids, cap_down, -1);
    lower = std::move(upper);
    lower_ids = std::move(upper_ids);
  }
  builder.caps(lower, lower_ids, all(lower), +1);
  if (result.contours == 0)
    throw InvalidInputError(fmt::format("contour tiling: isovalue {} HU selects no contour on any of the {} slices",
                                        isovalue_hu, dims[2]));

  // A reflecting geometry (det < 0) turns the index-space winding inside out.
  const glm::dmat3 m = field.geometry.direction * glm::dmat3(glm::dvec3(field.geometry.spacing.x, 0, 0),
                                                             glm::dvec3(0, field.geometry.spacing.y, 0),
                                                             glm::dvec3(0, 0, field.geometry.spacing.z));
  if (glm::determinant(m) < 0.0)
    for (auto& tri : triangles) std::swap(tri[1], tri[2]);
  if (options.smooth) result.mesh = smooth_mesh(result.mesh, options.smoothing, sub_progress(progress, 0.9, 1.0));
  report_progress(progress, "contour tiling", 1.0);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

TriMesh contour_tiling_surface(const Volume& field, double isovalue_hu, const ContourTilingOptions& options,
                               const ProgressCallback& progress) {
  return contour_tiling(field, isovalue_hu, options, progress).mesh;
}

}  // namespace ivorybill::surface
