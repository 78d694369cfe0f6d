// Contour tiling; see contour_tiling.h for the method and its sources.
#include "surface/contour_tiling.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "surface/contour_caps.h"
#include "surface/contour_correspondence.h"
#include "surface/slice_contours.h"

namespace ivorybill::surface {
namespace {

using Triangle = std::array<std::int32_t, 3>;

using ContourIds = std::vector<std::vector<std::int32_t>>;  // per contour of a slice, its vertex ids

// Vertex ids of every contour of a slice, appended to the mesh.
ContourIds add_vertices(const SliceContours& s, const ImageGeometry& g, std::vector<glm::dvec3>& vertices) {
  ContourIds ids(s.contours.size());
  for (std::size_t c = 0; c < s.contours.size(); ++c) {
    for (const glm::dvec2& p : s.contours[c].points) {
      ids[c].push_back(static_cast<std::int32_t>(vertices.size()));
      vertices.push_back(g.index_to_physical({p.x, p.y, static_cast<double>(s.k)}));
    }
  }
  return ids;
}

// What one slab (or an end slice) adds: triangles over the shared contour vertices (ids >= 0) and over
// vertices of its own (cap copies, id -1 - index into new_vertices), merged in slab order afterwards.
struct SlabOutput {
  std::vector<glm::dvec3> new_vertices;
  std::vector<Triangle> triangles;
  std::int64_t tiled_groups = 0, branchings = 0, bridges = 0, caps = 0;
};

struct Builder {
  const Volume& field;
  double iso;
  const ContourTilingOptions& options;
  const std::vector<glm::dvec3>& vertices;  // contour vertices of all slices so far; read only here
  SlabOutput& out;

  std::int32_t new_vertex(const glm::dvec3& p) const {
    out.new_vertices.push_back(p);
    return -static_cast<std::int32_t>(out.new_vertices.size());
  }

  double distance2(std::int32_t a, std::int32_t b) const {
    const glm::dvec3 d = vertices[static_cast<std::size_t>(a)] - vertices[static_cast<std::size_t>(b)];
    return glm::dot(d, d);
  }

  // Christiansen–Sederberg composite: the contours (each in its own orientation) joined one at a time by a
  // there-and-back bridge between the closest pair of vertices (Prim order), giving one closed sequence.
  // A slice's contours may be joined for the slab below and again for the slab above; there the bridge is
  // moved one vertex along both contours (which run in opposite directions where they face each other), so
  // the two bridges are different edges and each carries two triangles only.
  std::vector<std::int32_t> composite(const std::vector<const std::vector<std::int32_t>*>& parts, bool upper_side) const {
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
      if (upper_side) {
        best_p = (best_p + 1) % seq.size();
        best_q = (best_q + part.size() - 1) % part.size();
      }
      std::vector<std::int32_t> insert;
      insert.reserve(part.size() + 2);
      for (std::size_t s = 0; s <= part.size(); ++s) insert.push_back(part[(best_q + s) % part.size()]);
      insert.push_back(seq[best_p]);
      seq.insert(seq.begin() + static_cast<std::ptrdiff_t>(best_p + 1), insert.begin(), insert.end());
      ++out.bridges;
    }
    return seq;
  }

  // Minimum-area tiling (Fuchs–Kedem–Uselton) between the cyclic sequences `lower` (slice k) and `upper`
  // (slice k+1), both with material on the left seen from +k. Path (0,0) -> (m,n) on the unrolled
  // sequences; a step in i adds (b_i, b_i+1, t_j), a step in j adds (b_i, t_j+1, t_j): outward CCW. Every
  // cell on the path is a spanning edge b_i–t_j. A composite visits its bridge ends twice, so a path could
  // use the same spanning edge twice (four triangles on one edge); such steps are refused, tracing the
  // best path back from the predecessor whenever a repeated vertex is involved.
  void tile(const std::vector<std::int32_t>& lower, const std::vector<std::int32_t>& upper, bool branching) const {
    const std::size_t m = lower.size(), n = upper.size();
    auto repeats = [](const std::vector<std::int32_t>& seq) {
      std::vector<std::int32_t> sorted = seq;
      std::sort(sorted.begin(), sorted.end());
      std::vector<char> rep(seq.size(), 0);
      bool any = false;
      for (std::size_t p = 0; p < seq.size(); ++p) {
        const auto range = std::equal_range(sorted.begin(), sorted.end(), seq[p]);
        rep[p] = range.second - range.first > 1;
        any = any || rep[p];
      }
      return std::make_pair(rep, any);
    };
    const auto [rep_lower, any_lower] = repeats(lower);
    const auto [rep_upper, any_upper] = repeats(upper);
    const bool constrained = any_lower || any_upper;
    // Start at a close pair of vertices that occur once: nearest upper vertex to the first such lower
    // vertex, then the nearest lower vertex to that.
    std::size_t first = 0;
    while (first < m && rep_lower[first]) ++first;
    std::size_t j0 = 0, i0 = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j)
      if (double d = distance2(lower[first % m], upper[j]); !rep_upper[j] && d < best) best = d, j0 = j;
    best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < m; ++i)
      if (double d = distance2(lower[i], upper[j0]); !rep_lower[i] && d < best) best = d, i0 = i;
    // Unrolled copies (index m is index 0 again), so the inner loop does no modulo and no id lookups.
    std::vector<std::int32_t> bu(m + 1), tu(n + 1);
    std::vector<glm::dvec3> pb(m + 1), pt(n + 1);
    std::vector<char> rbu(m + 1), rtu(n + 1);
    for (std::size_t i = 0; i <= m; ++i) {
      bu[i] = lower[(i0 + i) % m];
      pb[i] = vertices[static_cast<std::size_t>(bu[i])];
      rbu[i] = rep_lower[(i0 + i) % m];
    }
    for (std::size_t j = 0; j <= n; ++j) {
      tu[j] = upper[(j0 + j) % n];
      pt[j] = vertices[static_cast<std::size_t>(tu[j])];
      rtu[j] = rep_upper[(j0 + j) % n];
    }
    auto b = [&](std::size_t i) { return bu[i]; };
    auto t = [&](std::size_t j) { return tu[j]; };
    auto rb = [&](std::size_t i) { return rbu[i] != 0; };
    auto rt = [&](std::size_t j) { return rtu[j] != 0; };
    auto tri_area = [](const glm::dvec3& p, const glm::dvec3& q, const glm::dvec3& r) {
      return 0.5 * glm::length(glm::cross(q - p, r - p));
    };

    // Band of allowed j per row i: the cells within band_vertices of the greedy path (Christiansen 1978:
    // advance on the side whose new spanning edge is shorter), which follows the two curves' mutual
    // correspondence; the minimum-area path departs from it only locally.
    std::vector<std::size_t> lo(m + 1, 0), hi(m + 1, n);
    const double cells = static_cast<double>(m) * static_cast<double>(n);
    const bool full = cells <= static_cast<double>(options.full_programme_max_cells) ||
                      (branching && cells <= static_cast<double>(options.branching_full_programme_max_cells));
    if (!full) {
      std::vector<std::size_t> g_lo(m + 1, n), g_hi(m + 1, 0);
      std::size_t i = 0, j = 0;
      g_lo[0] = 0;
      while (i < m || j < n) {
        const bool step_i = j == n || (i < m && glm::dot(pb[i + 1] - pt[j], pb[i + 1] - pt[j]) <= glm::dot(pb[i] - pt[j + 1], pb[i] - pt[j + 1]));
        if (step_i)
          ++i;
        else
          ++j;
        g_lo[i] = std::min(g_lo[i], j);
        g_hi[i] = std::max(g_hi[i], j);
      }
      const auto w = static_cast<std::size_t>(options.band_vertices) * (branching ? 4 : 1);
      for (std::size_t r = 0; r <= m; ++r) {
        lo[r] = g_lo[r] > w ? g_lo[r] - w : 0;
        hi[r] = std::min(n, g_hi[r] + w);
      }
      lo[0] = 0;
      hi[m] = n;
      for (std::size_t r = 1; r <= m; ++r) {
        lo[r] = std::max(lo[r], lo[r - 1]);
        hi[r] = std::max(hi[r], hi[r - 1]);
        lo[r] = std::min(lo[r], hi[r - 1]);  // (r, lo_r) reachable from row r-1
      }
    }
    std::vector<std::size_t> offset(m + 2, 0);
    std::vector<double> cost;
    std::vector<char> from_lower;
    // How far the best path into a cell ran along i = 0 (run_j) and along j = 0 (run_i) at its start. The
    // unrolled rows i = 0 and i = m are the same vertex b_0 (likewise j = 0 and j = n): cells (0, j) and
    // (m, j) are the same spanning edge, so a path that started up column 0 past j may not end through (m, j).
    std::vector<std::int32_t> run_i, run_j;
    auto allocate = [&] {
      for (std::size_t i = 0; i <= m; ++i) offset[i + 1] = offset[i] + (hi[i] - lo[i] + 1);
      cost.assign(offset[m + 1], 0.0);
      from_lower.assign(offset[m + 1], 0);
      run_i.assign(offset[m + 1], 0);
      run_j.assign(offset[m + 1], 0);
    };
    allocate();
    auto cell_of = [&](std::size_t i, std::size_t j) { return offset[i] + (j - lo[i]); };
    // First unrolled position of each position's vertex (itself when it occurs once): a repeat of the
    // spanning edge b_i–t_j can only lie at rows >= first_b[i] and columns >= first_t[j].
    auto first_positions = [](std::size_t count, auto&& at) {
      std::vector<std::size_t> first(count + 1);
      std::unordered_map<std::int32_t, std::size_t> seen;
      for (std::size_t p = 0; p <= count; ++p) first[p] = seen.emplace(at(p), p).first->second;
      return first;
    };
    const std::vector<std::size_t> first_b = constrained ? first_positions(m, b) : std::vector<std::size_t>{};
    const std::vector<std::size_t> first_t = constrained ? first_positions(n, t) : std::vector<std::size_t>{};
    // Whether the best path into (pi, pj), inclusive, already uses the spanning edge b_i–t_j.
    auto path_uses = [&](std::size_t pi, std::size_t pj, std::size_t i, std::size_t j) {
      const std::int32_t x = b(i), y = t(j);
      const std::size_t need_i = first_b[i], need_j = first_t[j];
      while (pi >= need_i && pj >= need_j) {
        if (b(pi) == x && t(pj) == y) return true;
        if (pi == 0 && pj == 0) return false;
        if (from_lower[cell_of(pi, pj)])
          --pi;
        else
          --pj;
      }
      return false;
    };
    auto run = [&](bool refuse_repeats) {
      std::fill(cost.begin(), cost.end(), std::numeric_limits<double>::infinity());
      for (std::size_t i = 0; i <= m; ++i)
        for (std::size_t j = lo[i]; j <= hi[i]; ++j) {
          const std::size_t cell = cell_of(i, j);
          if (i == 0 && j == 0) {
            cost[cell] = 0.0;
            continue;
          }
          const bool end = i == m && j == n;
          const bool check = refuse_repeats && (rb(i) || rt(j)) && !end;
          auto allowed = [&](std::size_t pc, std::size_t pi, std::size_t pj) {
            if (cost[pc] == std::numeric_limits<double>::infinity()) return false;
            if (!end && i == m && static_cast<std::size_t>(run_j[pc]) >= j) return false;
            if (!end && j == n && static_cast<std::size_t>(run_i[pc]) >= i) return false;
            return !(check && path_uses(pi, pj, i, j));
          };
          if (i > 0 && j >= lo[i - 1] && j <= hi[i - 1]) {
            const std::size_t pc = cell_of(i - 1, j);
            const double c = cost[pc] + tri_area(pb[i - 1], pb[i], pt[j]);
            if (c < cost[cell] && allowed(pc, i - 1, j)) {
              cost[cell] = c, from_lower[cell] = 1;
              run_i[cell] = j == 0 ? static_cast<std::int32_t>(i) : run_i[pc];
              run_j[cell] = run_j[pc];
            }
          }
          if (j > lo[i]) {
            const std::size_t pc = cell - 1;
            const double c = cost[pc] + tri_area(pb[i], pt[j], pt[j - 1]);
            if (c < cost[cell] && allowed(pc, i, j - 1)) {
              cost[cell] = c, from_lower[cell] = 0;
              run_j[cell] = i == 0 ? static_cast<std::int32_t>(j) : run_j[pc];
              run_i[cell] = run_i[pc];
            }
          }
        }
      return cost[cell_of(m, n)] < std::numeric_limits<double>::infinity();
    };
    // Refusing repeats can leave no path inside the band (rarely); then the full table is searched, and
    // only if that fails too is the unconstrained optimum taken.
    if (!run(constrained)) {
      if (!full) {
        std::fill(lo.begin(), lo.end(), 0);
        std::fill(hi.begin(), hi.end(), n);
        allocate();
      }
      if (!run(constrained) && constrained) run(false);
    }
    std::size_t i = m, j = n;
    while (i > 0 || j > 0) {
      if (from_lower[cell_of(i, j)]) {
        out.triangles.push_back({b(i - 1), b(i), t(j)});
        --i;
      } else {
        out.triangles.push_back({b(i), t(j), t(j - 1)});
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
          copy.push_back(new_vertex(field.geometry.index_to_physical({p.x, p.y, z})));
        }
        const auto& lower = dk > 0 ? orig : copy;
        const auto& upper = dk > 0 ? copy : orig;
        const std::size_t n = pts.size();
        for (std::size_t i = 0; i < n; ++i) {
          const std::size_t i1 = (i + 1) % n;
          out.triangles.push_back({lower[i], lower[i1], upper[i]});
          out.triangles.push_back({lower[i1], upper[i1], upper[i]});
        }
        ring_ids.push_back(std::move(copy));
      }
      // Triangles come counter-clockwise in (i, j), i.e. facing +k for a counter-clockwise outer ring. A cap
      // facing +k keeps the winding of its outer ring's contour, one facing -k reverses it.
      const bool flip = s.contours[static_cast<std::size_t>(r)].hole() != (dk < 0);
      for (Triangle tri : detail::triangulate_polygon_with_holes(rings, ring_ids)) {
        if (flip) std::swap(tri[1], tri[2]);
        out.triangles.push_back(tri);
      }
      ++out.caps;
    }
  }
};

// One unit of parallel work: the slab between two slices (tilings and the caps of unmatched contours), or
// the outer cap of the first (upper only) or last (lower only) slice.
struct SlabTask {
  const SliceContours* lower = nullptr;
  const ContourIds* lower_ids = nullptr;
  const SliceContours* upper = nullptr;
  const ContourIds* upper_ids = nullptr;
};

std::vector<int> all_contours(const SliceContours& s) {
  std::vector<int> v(s.contours.size());
  for (std::size_t c = 0; c < v.size(); ++c) v[c] = static_cast<int>(c);
  return v;
}

void run_slab(const SlabTask& task, const Builder& builder) {
  if (!task.upper) return builder.caps(*task.lower, *task.lower_ids, all_contours(*task.lower), +1);
  if (!task.lower) return builder.caps(*task.upper, *task.upper_ids, all_contours(*task.upper), -1);
  const SliceContours& lower = *task.lower;
  const SliceContours& upper = *task.upper;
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
    for (int c : g.lower) lp.push_back(&(*task.lower_ids)[static_cast<std::size_t>(c)]);
    for (int c : g.upper) up.push_back(&(*task.upper_ids)[static_cast<std::size_t>(c)]);
    builder.tile(lp.size() == 1 ? *lp[0] : builder.composite(lp, false), up.size() == 1 ? *up[0] : builder.composite(up, true),
                 g.branching());
    ++builder.out.tiled_groups;
    builder.out.branchings += g.branching();
  }
  builder.caps(lower, *task.lower_ids, cap_up, +1);
  builder.caps(upper, *task.upper_ids, cap_down, -1);
}

}  // namespace

std::string ContourTilingOptions::validate() const {
  if (max_contours_per_slice < 1 || max_contours_per_slice > 10000000)
    return fmt::format("max_contours_per_slice = {} must be in 1 … 10000000", max_contours_per_slice);
  if (band_vertices < 1) return fmt::format("band_vertices = {} must be >= 1", band_vertices);
  if (full_programme_max_cells < 0) return fmt::format("full_programme_max_cells = {} must be >= 0", full_programme_max_cells);
  if (branching_full_programme_max_cells < 0)
    return fmt::format("branching_full_programme_max_cells = {} must be >= 0", branching_full_programme_max_cells);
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

  // Slices are taken in chunks (bounded memory: each keeps an owner image); within a chunk, contours are
  // extracted and slabs tiled in parallel, and merged in slice order so the mesh does not depend on threads.
  constexpr std::int64_t chunk = 32;
  SliceContours previous;
  ContourIds previous_ids;
  bool have_previous = false;
  for (std::int64_t k0 = 0; k0 < dims[2]; k0 += chunk) {
    report_progress(progress, "contour tiling", static_cast<double>(k0) / static_cast<double>(dims[2]));
    const std::int64_t k1 = std::min(dims[2], k0 + chunk);
    std::vector<SliceContours> slices(static_cast<std::size_t>(k1 - k0));
    tbb::parallel_for(k0, k1, [&](std::int64_t k) {
      slices[static_cast<std::size_t>(k - k0)] = extract_slice_contours(field, isovalue_hu, k, options.max_contours_per_slice);
    });
    std::vector<ContourIds> ids;
    for (const SliceContours& s : slices) {
      ids.push_back(add_vertices(s, field.geometry, vertices));
      if (!s.contours.empty()) ++result.slices;
      result.contours += static_cast<std::int64_t>(s.contours.size());
      for (const auto& c : s.contours) result.holes += c.hole();
    }
    std::vector<SlabTask> tasks;
    if (k0 == 0) tasks.push_back({nullptr, nullptr, &slices[0], &ids[0]});
    if (have_previous) tasks.push_back({&previous, &previous_ids, &slices[0], &ids[0]});
    for (std::size_t s = 0; s + 1 < slices.size(); ++s) tasks.push_back({&slices[s], &ids[s], &slices[s + 1], &ids[s + 1]});
    if (k1 == dims[2]) tasks.push_back({&slices.back(), &ids.back(), nullptr, nullptr});
    std::vector<SlabOutput> outputs(tasks.size());
    tbb::parallel_for(std::size_t{0}, tasks.size(), [&](std::size_t t) {
      run_slab(tasks[t], Builder{field, isovalue_hu, options, vertices, outputs[t]});
    });
    for (SlabOutput& o : outputs) {
      const auto base = static_cast<std::int32_t>(vertices.size());
      vertices.insert(vertices.end(), o.new_vertices.begin(), o.new_vertices.end());
      for (Triangle tri : o.triangles) {
        for (auto& v : tri)
          if (v < 0) v = base + (-v - 1);
        triangles.push_back(tri);
      }
      result.tiled_groups += o.tiled_groups;
      result.branchings += o.branchings;
      result.bridges += o.bridges;
      result.caps += o.caps;
    }
    previous = std::move(slices.back());
    previous_ids = std::move(ids.back());
    have_previous = true;
  }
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
