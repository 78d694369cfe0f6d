#include "fem/membrane_sheet.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "fem/tetgen_check.h"

namespace ivorybill::fem {

namespace {

// A scalar grid over the sheet's plane: cell (i, j) has its centre at origin + (i, j) * cell.
struct PlaneGrid {
  int nx = 0, ny = 0;
  glm::dvec2 origin{0.0};
  double cell = 1.0;
  std::vector<double> v;
  double& at(int i, int j) { return v[static_cast<std::size_t>(j * nx + i)]; }
  double at(int i, int j) const { return v[static_cast<std::size_t>(j * nx + i)]; }
  // Bilinear, clamped to the grid.
  double sample(const glm::dvec2& p) const {
    const glm::dvec2 f = (p - origin) / cell;
    const double fx = std::clamp(f.x, 0.0, nx - 1.000001), fy = std::clamp(f.y, 0.0, ny - 1.000001);
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    const double tx = fx - i, ty = fy - j;
    return (1 - tx) * (1 - ty) * at(i, j) + tx * (1 - ty) * at(i + 1, j) + (1 - tx) * ty * at(i, j + 1) +
           tx * ty * at(i + 1, j + 1);
  }
  glm::dvec2 gradient(const glm::dvec2& p) const {
    const double h = 0.25 * cell;
    return {(sample(p + glm::dvec2(h, 0)) - sample(p - glm::dvec2(h, 0))) / (2 * h),
            (sample(p + glm::dvec2(0, h)) - sample(p - glm::dvec2(0, h))) / (2 * h)};
  }
  // One Jacobi sweep of averaging with the 4 neighbours where `movable`.
  void smooth(const std::vector<std::uint8_t>& movable) {
    std::vector<double> next = v;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!movable[static_cast<std::size_t>(j * nx + i)]) continue;
        double sum = 0.0;
        int n = 0;
        for (const auto& [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int a = i + di, b = j + dj;
          if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
          sum += at(a, b);
          ++n;
        }
        next[static_cast<std::size_t>(j * nx + i)] = 0.5 * at(i, j) + 0.5 * sum / n;
      }
    v = std::move(next);
  }
};

// The largest 4-connected set of `on` cells.
std::vector<std::uint8_t> largest_region(const std::vector<std::uint8_t>& on, int nx, int ny) {
  std::vector<int> id(on.size(), -1);
  std::vector<std::size_t> sizes;
  for (std::size_t s = 0; s < on.size(); ++s) {
    if (!on[s] || id[s] >= 0) continue;
    const int label = static_cast<int>(sizes.size());
    std::vector<std::size_t> stack{s};
    id[s] = label;
    std::size_t count = 0;
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      ++count;
      const int i = static_cast<int>(c % static_cast<std::size_t>(nx)),
                j = static_cast<int>(c / static_cast<std::size_t>(nx));
      for (const auto& [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int a = i + di, b = j + dj;
        if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
        const std::size_t n = static_cast<std::size_t>(b * nx + a);
        if (on[n] && id[n] < 0) {
          id[n] = label;
          stack.push_back(n);
        }
      }
    }
    sizes.push_back(count);
  }
  std::vector<std::uint8_t> out(on.size(), 0);
  if (sizes.empty()) return out;
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (std::size_t s = 0; s < on.size(); ++s) out[s] = id[s] == best;
  return out;
}

// Dilation (grow = true) or erosion by one cell over the 8-neighbourhood.
std::vector<std::uint8_t> morph(const std::vector<std::uint8_t>& on, int nx, int ny, bool grow) {
  std::vector<std::uint8_t> out(on.size(), 0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      bool any = false, all = true;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj;
          const bool v = a >= 0 && b >= 0 && a < nx && b < ny && on[static_cast<std::size_t>(b * nx + a)];
          any = any || v;
          all = all && v;
        }
      out[static_cast<std::size_t>(j * nx + i)] = grow ? any : all;
    }
  return out;
}

double signed_area(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
  return 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
}

MembraneSheet build_sheet(const std::vector<glm::dvec3>& points, const glm::dvec3& preferred_normal,
                          const MembraneSheetOptions& o) {
  if (!(o.thickness_mm > 0.0) || !(o.cell_mm > 0.0) || !(o.edge_mm >= o.cell_mm) || o.smoothing_iterations < 0)
    throw InvalidInputError(fmt::format(
        "membrane sheet: thickness {} mm, cell {} mm and edge {} mm must be positive with the edge at least the "
        "cell, smoothing_iterations {} >= 0",
        o.thickness_mm, o.cell_mm, o.edge_mm, o.smoothing_iterations));
  if (points.size() < 10)
    throw InvalidInputError(
        fmt::format("membrane sheet: {} voxels are too few for a sheet (10 at least)", points.size()));

  // 1. The plane: the principal axes of the points; the normal is the least spread one.
  MembraneSheet out;
  glm::dvec3 c(0.0);
  for (const glm::dvec3& p : points) c += p / static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const glm::dvec3& p : points) {
    const Eigen::Vector3d d(p.x - c.x, p.y - c.y, p.z - c.z);
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const auto axis = [&](int k) {
    const Eigen::Vector3d e = eig.eigenvectors().col(k);
    return glm::dvec3(e.x(), e.y(), e.z());
  };
  glm::dvec3 n = axis(0), a1 = axis(2);
  if (glm::dot(n, preferred_normal) < 0) n = -n;
  const glm::dvec3 a2 = glm::cross(n, a1);  // (a1, a2, n) right-handed: CCW in (u, v) is CCW seen from +n
  out.centroid = c;
  out.normal = n;

  // The occupied cells and the mean offset of each.
  glm::dvec2 lo(1e300), hi(-1e300);
  std::vector<glm::dvec3> local;  // (u, v, offset)
  for (const glm::dvec3& p : points) {
    const glm::dvec3 d = p - c;
    local.emplace_back(glm::dot(d, a1), glm::dot(d, a2), glm::dot(d, n));
    lo = glm::min(lo, glm::dvec2(local.back()));
    hi = glm::max(hi, glm::dvec2(local.back()));
  }
  PlaneGrid height;
  height.cell = o.cell_mm;
  height.origin = lo - 3.0 * o.cell_mm;
  height.nx = static_cast<int>(std::ceil((hi.x - lo.x) / o.cell_mm)) + 7;
  height.ny = static_cast<int>(std::ceil((hi.y - lo.y) / o.cell_mm)) + 7;
  const std::size_t cells = static_cast<std::size_t>(height.nx) * static_cast<std::size_t>(height.ny);
  height.v.assign(cells, 0.0);
  std::vector<double> weight(cells, 0.0);
  std::vector<std::uint8_t> occupied(cells, 0);
  for (const glm::dvec3& l : local) {
    const int i = static_cast<int>(std::lround((l.x - height.origin.x) / o.cell_mm));
    const int j = static_cast<int>(std::lround((l.y - height.origin.y) / o.cell_mm));
    const std::size_t k = static_cast<std::size_t>(j * height.nx + i);
    occupied[k] = 1;
    height.v[k] += l.z;
    weight[k] += 1.0;
  }
  for (std::size_t k = 0; k < cells; ++k)
    if (weight[k] > 0) height.v[k] /= weight[k];
  // Closing by one cell, holes filled (what the border cannot reach), the largest piece.
  std::vector<std::uint8_t> region = morph(morph(occupied, height.nx, height.ny, true), height.nx, height.ny, false);
  {
    std::vector<std::uint8_t> empty(cells), outside;
    for (std::size_t k = 0; k < cells; ++k) empty[k] = !region[k];
    // The empty cells connected to the grid's corner (which the margin keeps empty) are outside.
    outside = largest_region(empty, height.nx, height.ny);
    for (std::size_t k = 0; k < cells; ++k) region[k] = !outside[k];
  }
  region = largest_region(region, height.nx, height.ny);
  // The height where no voxel says: diffused from the cells that have one, then everything smoothed a little.
  std::vector<std::uint8_t> unknown(cells), everywhere(cells, 1);
  for (std::size_t k = 0; k < cells; ++k) unknown[k] = weight[k] == 0.0;
  for (int it = 0; it < 4 * (height.nx + height.ny); ++it) height.smooth(unknown);
  for (int it = 0; it < o.smoothing_iterations; ++it) height.smooth(everywhere);

  // 2. The outline's signed distance (mm, negative inside), from cell centres to the nearest cell of the other
  // kind less half a cell, smoothed.
  std::vector<std::pair<int, int>> inside_border, outside_border;
  for (int j = 0; j < height.ny; ++j)
    for (int i = 0; i < height.nx; ++i) {
      const bool in = region[static_cast<std::size_t>(j * height.nx + i)];
      bool border = false;
      for (const auto& [di, dj] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        const int a = i + di, b = j + dj;
        if (a < 0 || b < 0 || a >= height.nx || b >= height.ny) continue;
        border = border || region[static_cast<std::size_t>(b * height.nx + a)] != in;
      }
      if (border) (in ? inside_border : outside_border).emplace_back(i, j);
    }
  PlaneGrid sdf = height;
  for (int j = 0; j < height.ny; ++j)
    for (int i = 0; i < height.nx; ++i) {
      const bool in = region[static_cast<std::size_t>(j * height.nx + i)];
      double best = 1e300;
      for (const auto& [bi, bj] : in ? outside_border : inside_border)
        best = std::min(best, static_cast<double>((bi - i) * (bi - i) + (bj - j) * (bj - j)));
      const double d = (std::sqrt(best) - 0.5) * o.cell_mm;
      sdf.at(i, j) = in ? -d : d;
    }
  for (int it = 0; it < o.smoothing_iterations; ++it) sdf.smooth(everywhere);

  // The lattice: rows h sqrt(3)/2 apart, every other row shifted by h/2.
  const double h = o.edge_mm, row = h * std::sqrt(3.0) / 2.0;
  const glm::dvec2 g0 = sdf.origin, g1 = sdf.origin + o.cell_mm * glm::dvec2(sdf.nx - 1, sdf.ny - 1);
  const int cols = static_cast<int>((g1.x - g0.x) / h) + 2, rows = static_cast<int>((g1.y - g0.y) / row) + 1;
  std::vector<glm::dvec2> lattice;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) lattice.emplace_back(g0.x + (i + (j % 2 ? 0.5 : 0.0)) * h, g0.y + j * row);
  const auto node = [&](int i, int j) { return static_cast<std::int32_t>(j * cols + i); };
  std::vector<std::array<std::int32_t, 3>> tris;
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i + 1 < cols; ++i) {
      // Even rows: the row above is shifted right; odd rows: left.
      const bool even = j % 2 == 0;
      const std::array<std::int32_t, 3> t1 = even ? std::array{node(i, j), node(i + 1, j), node(i, j + 1)}
                                                  : std::array{node(i, j), node(i + 1, j), node(i + 1, j + 1)};
      const std::array<std::int32_t, 3> t2 = even ? std::array{node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)}
                                                  : std::array{node(i, j), node(i + 1, j + 1), node(i, j + 1)};
      for (const auto& t : {t1, t2}) {
        const glm::dvec2 centre = (lattice[static_cast<std::size_t>(t[0])] + lattice[static_cast<std::size_t>(t[1])] +
                                   lattice[static_cast<std::size_t>(t[2])]) /
                                  3.0;
        bool keep = sdf.sample(centre) < 0.0;
        for (std::int32_t v : t) keep = keep && sdf.sample(lattice[static_cast<std::size_t>(v)]) < 0.5 * h;
        if (keep) tris.push_back(t);
      }
    }
  // Non-manifold vertices (two fans meeting at a point) lose the triangles of their smaller fans: drop the
  // triangles at a vertex with more than two boundary edges until none is left; then the largest piece.
  for (int round = 0; round < 100; ++round) {
    std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
    for (const auto& t : tris)
      for (int e = 0; e < 3; ++e) {
        const std::int32_t a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
        ++edges[{std::min(a, b), std::max(a, b)}];
      }
    std::map<std::int32_t, int> boundary_degree;
    for (const auto& [e, count] : edges)
      if (count == 1) {
        ++boundary_degree[e.first];
        ++boundary_degree[e.second];
      }
    std::set<std::int32_t> pinched;
    for (const auto& [v, d] : boundary_degree)
      if (d > 2) pinched.insert(v);
    if (pinched.empty()) break;
    std::vector<std::array<std::int32_t, 3>> kept;
    for (const auto& t : tris) {
      int touching = 0;
      for (std::int32_t v : t) touching += pinched.count(v) ? 1 : 0;
      // A triangle with two boundary edges at a pinch is the dangling one; dropping those first keeps the bulk.
      int boundary_edges = 0;
      for (int e = 0; e < 3; ++e) {
        const std::int32_t a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
        boundary_edges += edges[{std::min(a, b), std::max(a, b)}] == 1;
      }
      if (!(touching > 0 && boundary_edges >= (round < 50 ? 2 : 1))) kept.push_back(t);
    }
    tris = std::move(kept);
  }
  {  // the largest edge-connected piece
    std::map<std::pair<std::int32_t, std::int32_t>, std::vector<std::size_t>> by_edge;
    for (std::size_t t = 0; t < tris.size(); ++t)
      for (int e = 0; e < 3; ++e) {
        const std::int32_t a = tris[t][static_cast<std::size_t>(e)], b = tris[t][static_cast<std::size_t>((e + 1) % 3)];
        by_edge[{std::min(a, b), std::max(a, b)}].push_back(t);
      }
    std::vector<int> piece(tris.size(), -1);
    std::vector<std::size_t> size;
    for (std::size_t s = 0; s < tris.size(); ++s) {
      if (piece[s] >= 0) continue;
      const int id = static_cast<int>(size.size());
      size.push_back(0);
      std::vector<std::size_t> stack{s};
      piece[s] = id;
      while (!stack.empty()) {
        const std::size_t t = stack.back();
        stack.pop_back();
        ++size.back();
        for (int e = 0; e < 3; ++e) {
          const std::int32_t a = tris[t][static_cast<std::size_t>(e)],
                             b = tris[t][static_cast<std::size_t>((e + 1) % 3)];
          for (std::size_t u : by_edge[{std::min(a, b), std::max(a, b)}])
            if (piece[u] < 0) {
              piece[u] = id;
              stack.push_back(u);
            }
        }
      }
    }
    if (size.empty())
      throw InvalidInputError(fmt::format(
          "membrane sheet: the outline ({:.0f} mm^2 over {} cells of {} mm) holds no triangle of edge {} mm: the "
          "membrane is smaller than its mesh can resolve; give a smaller edge",
          static_cast<double>(std::count(region.begin(), region.end(), 1)) * o.cell_mm * o.cell_mm,
          std::count(region.begin(), region.end(), 1), o.cell_mm, h));
    const int best = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
    std::vector<std::array<std::int32_t, 3>> kept;
    for (std::size_t t = 0; t < tris.size(); ++t)
      if (piece[t] == best) kept.push_back(tris[t]);
    tris = std::move(kept);
  }
  // Compact the vertices.
  std::map<std::int32_t, std::int32_t> remap;
  std::vector<glm::dvec2> uv;
  for (auto& t : tris)
    for (std::int32_t& v : t) {
      const auto [it, fresh] = remap.try_emplace(v, static_cast<std::int32_t>(uv.size()));
      if (fresh) uv.push_back(lattice[static_cast<std::size_t>(v)]);
      v = it->second;
    }
  std::map<std::pair<std::int32_t, std::int32_t>, int> edge_count;
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) {
      const std::int32_t a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
      ++edge_count[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<std::uint8_t> on_rim(uv.size(), 0);
  for (const auto& [e, count] : edge_count)
    if (count == 1) on_rim[static_cast<std::size_t>(e.first)] = on_rim[static_cast<std::size_t>(e.second)] = 1;
  const auto all_positive = [&](const std::vector<glm::dvec2>& p) {
    for (const auto& t : tris)
      if (signed_area(p[static_cast<std::size_t>(t[0])], p[static_cast<std::size_t>(t[1])],
                      p[static_cast<std::size_t>(t[2])]) < 0.1 * h * h * std::sqrt(3.0) / 4.0)
        return false;
    return true;
  };
  // The rim onto the outline (Newton steps on the distance), then the inner vertices relaxed towards their
  // neighbours' mean; a move that would crush or flip a triangle is not made.
  for (std::size_t v = 0; v < uv.size(); ++v) {
    if (!on_rim[v]) continue;
    std::vector<glm::dvec2> trial = uv;
    for (int step = 0; step < 3; ++step) {
      const glm::dvec2 grad = sdf.gradient(trial[v]);
      const double g2 = glm::dot(grad, grad);
      if (g2 < 1e-12) break;
      trial[v] -= sdf.sample(trial[v]) * grad / g2;
    }
    if (glm::length(trial[v] - uv[v]) < 0.5 * h && all_positive(trial)) uv = std::move(trial);
  }
  std::vector<std::vector<std::int32_t>> neighbours(uv.size());
  for (const auto& [e, count] : edge_count) {
    neighbours[static_cast<std::size_t>(e.first)].push_back(e.second);
    neighbours[static_cast<std::size_t>(e.second)].push_back(e.first);
  }
  for (int it = 0; it < 3; ++it) {
    std::vector<glm::dvec2> trial = uv;
    for (std::size_t v = 0; v < uv.size(); ++v) {
      if (on_rim[v] || neighbours[v].empty()) continue;
      glm::dvec2 mean(0.0);
      for (std::int32_t u : neighbours[v])
        mean += uv[static_cast<std::size_t>(u)] / static_cast<double>(neighbours[v].size());
      trial[v] = mean;
    }
    if (all_positive(trial)) uv = std::move(trial);
  }

  // 3. Lifted onto the mid-surface, offset both ways along the vertex normals, the rim walled.
  const std::size_t nv = uv.size();
  out.mid_surface.triangles = tris;
  for (const glm::dvec2& p : uv) out.mid_surface.vertices.push_back(c + p.x * a1 + p.y * a2 + height.sample(p) * n);
  std::vector<glm::dvec3> vertex_normal(nv, glm::dvec3(0.0));
  for (const auto& t : tris) {
    const glm::dvec3& p0 = out.mid_surface.vertices[static_cast<std::size_t>(t[0])];
    const glm::dvec3 an = glm::cross(out.mid_surface.vertices[static_cast<std::size_t>(t[1])] - p0,
                                     out.mid_surface.vertices[static_cast<std::size_t>(t[2])] - p0);
    out.area_mm2 += 0.5 * glm::length(an);
    for (std::int32_t v : t) vertex_normal[static_cast<std::size_t>(v)] += an;
  }
  const double half = 0.5 * o.thickness_mm;
  const auto top = [&](std::int32_t v) { return v; };
  const auto mid = [&](std::int32_t v) { return static_cast<std::int32_t>(nv) + v; };
  const auto bottom = [&](std::int32_t v) { return static_cast<std::int32_t>(2 * nv) + v; };
  out.surface.vertices.resize(3 * nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const glm::dvec3 nn = glm::normalize(vertex_normal[v]);
    out.surface.vertices[v] = out.mid_surface.vertices[v] + half * nn;
    out.surface.vertices[nv + v] = out.mid_surface.vertices[v];
    out.surface.vertices[2 * nv + v] = out.mid_surface.vertices[v] - half * nn;
  }
  for (const auto& t : tris) {
    out.surface.triangles.push_back({top(t[0]), top(t[1]), top(t[2])});
    out.surface.triangles.push_back({bottom(t[0]), bottom(t[2]), bottom(t[1])});
    out.interior_triangles.push_back({mid(t[0]), mid(t[1]), mid(t[2])});
    for (int e = 0; e < 3; ++e) {
      const std::int32_t a = t[static_cast<std::size_t>(e)], b = t[static_cast<std::size_t>((e + 1) % 3)];
      if (edge_count[{std::min(a, b), std::max(a, b)}] != 1) continue;
      // The rim edge a -> b runs counter-clockwise seen from +n, so outside is (b - a) x n: the wall's quads
      // bottom-to-mid and mid-to-top, wound outward.
      out.surface.triangles.push_back({bottom(a), bottom(b), mid(b)});
      out.surface.triangles.push_back({bottom(a), mid(b), mid(a)});
      out.surface.triangles.push_back({mid(a), mid(b), top(b)});
      out.surface.triangles.push_back({mid(a), top(b), top(a)});
    }
  }
  for (std::size_t v = 0; v < nv; ++v)
    if (on_rim[v]) out.rim.push_back(static_cast<std::int32_t>(v));
  return out;
}

}  // namespace

MembraneSheet membrane_sheet(const std::vector<glm::dvec3>& points, const glm::dvec3& preferred_normal,
                             const MembraneSheetOptions& options) {
  // Where the mid-surface bends tighter than half the thickness, the offset sides cross: TetGen's -d check
  // finds it, and the height field is smoothed more (fourfold, three times at most) until they do not.
  MembraneSheetOptions o = options;
  for (int attempt = 0;; ++attempt) {
    MembraneSheet sheet = build_sheet(points, preferred_normal, o);
    TriMesh plc = sheet.surface;
    plc.triangles.insert(plc.triangles.end(), sheet.interior_triangles.begin(), sheet.interior_triangles.end());
    const TetgenCheckResult check = tetgen_check(plc);
    if (check.detect_ran && check.self_intersection_free) {
      sheet.smoothing_iterations = o.smoothing_iterations;
      return sheet;
    }
    if (attempt == 3 || !check.detect_ran)
      throw InvalidInputError(fmt::format(
          "membrane sheet: the slab intersects itself ({} of its triangles, TetGen -d{}) after {} smoothing "
          "iterations of its mid-surface: the membrane folds tighter than half its thickness ({} mm); give a "
          "smaller thickness or edge",
          check.intersecting_triangles.size(), check.error.empty() ? "" : ": " + check.error, o.smoothing_iterations,
          0.5 * o.thickness_mm));
    o.smoothing_iterations = std::max(4, 4 * o.smoothing_iterations);
  }
}

}  // namespace ivorybill::fem
