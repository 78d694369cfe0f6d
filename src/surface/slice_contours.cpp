// Marching squares on one axial slice; see slice_contours.h for the conventions.
#include "surface/slice_contours.h"

#include <algorithm>
#include <limits>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::surface {

SliceContours extract_slice_contours(const Volume& field, double isovalue_hu, std::int64_t k, int max_contours,
                                     const std::string& option_name) {
  const std::int64_t nx = field.geometry.dims[0], ny = field.geometry.dims[1];
  if (k < 0 || k >= field.geometry.dims[2])
    throw InvalidInputError(fmt::format("contour slice k = {} is outside the volume (0 … {})", k, field.geometry.dims[2] - 1));
  SliceContours out;
  out.k = k;
  out.nx = nx;
  out.ny = ny;
  const std::int16_t* slice = field.voxels.data() + static_cast<std::size_t>(k * nx * ny);
  constexpr double outside = -std::numeric_limits<double>::infinity();
  auto value = [&](std::int64_t i, std::int64_t j) -> double {
    if (i < 0 || j < 0 || i >= nx || j >= ny) return outside;
    return slice[j * nx + i];
  };

  // Crossing vertices, one per grid edge: horizontal edges (i, j)-(i+1, j), i in [-1, nx-1], j in [0, ny-1];
  // vertical edges (i, j)-(i, j+1), i in [0, nx-1], j in [-1, ny-1].
  std::vector<std::int32_t> hv(static_cast<std::size_t>((nx + 1) * ny), -1), vv(static_cast<std::size_t>(nx * (ny + 1)), -1);
  std::vector<glm::dvec2> pos;
  std::vector<std::int32_t> next;
  // Fraction along an edge from a (at 0) to b (at 1) where the field crosses the isovalue. Kept off the grid
  // points so that vertices on different edges never coincide; off-grid neighbours count as a quarter voxel away.
  auto crossing = [&](double a, double b) {
    if (a == outside) return 0.75;
    if (b == outside) return 0.25;
    return std::clamp((isovalue_hu - a) / (b - a), 1e-3, 1.0 - 1e-3);
  };
  auto h_vertex = [&](std::int64_t i, std::int64_t j) {
    std::int32_t& v = hv[static_cast<std::size_t>(j * (nx + 1) + i + 1)];
    if (v < 0) {
      v = static_cast<std::int32_t>(pos.size());
      pos.emplace_back(static_cast<double>(i) + crossing(value(i, j), value(i + 1, j)), static_cast<double>(j));
      next.push_back(-1);
    }
    return v;
  };
  auto v_vertex = [&](std::int64_t i, std::int64_t j) {
    std::int32_t& v = vv[static_cast<std::size_t>((j + 1) * nx + i)];
    if (v < 0) {
      v = static_cast<std::int32_t>(pos.size());
      pos.emplace_back(static_cast<double>(i), static_cast<double>(j) + crossing(value(i, j), value(i, j + 1)));
      next.push_back(-1);
    }
    return v;
  };

  // Inside flags with a one-voxel border of "outside", and which padded rows hold any inside point, so
  // empty stretches of the slice cost one byte test per cell.
  const std::int64_t px = nx + 2;
  std::vector<std::uint8_t> pin(static_cast<std::size_t>(px * (ny + 2)), 0), row_any(static_cast<std::size_t>(ny + 2), 0);
  for (std::int64_t j = 0; j < ny; ++j) {
    std::uint8_t any = 0;
    std::uint8_t* row = pin.data() + (j + 1) * px + 1;
    const std::int16_t* src = slice + j * nx;
    for (std::int64_t i = 0; i < nx; ++i) {
      row[i] = static_cast<double>(src[i]) >= isovalue_hu;
      any |= row[i];
    }
    row_any[static_cast<std::size_t>(j + 1)] = any;
  }

  // Cells (i, j)-(i+1, j+1); corners c0..c3 counter-clockwise, edge m runs from corner m to corner m+1.
  // A contour segment runs from an edge going inside->outside (counter-clockwise around the cell) to the
  // next edge going outside->inside, which leaves the material on its left. In a saddle with the centre
  // outside the pairing is with the previous such edge instead, which separates the two inside corners.
  for (std::int64_t j = -1; j < ny; ++j) {
    if (!row_any[static_cast<std::size_t>(j + 1)] && !row_any[static_cast<std::size_t>(j + 2)]) continue;
    const std::uint8_t* r0 = pin.data() + (j + 1) * px + 1;  // row j, r0[i] for i in [-1, nx]
    const std::uint8_t* r1 = r0 + px;                        // row j + 1
    for (std::int64_t i = -1; i < nx; ++i) {
      const bool in[4] = {r0[i] != 0, r0[i + 1] != 0, r1[i + 1] != 0, r1[i] != 0};
      const int code = in[0] | in[1] << 1 | in[2] << 2 | in[3] << 3;
      if (code == 0 || code == 15) continue;
      auto edge_vertex = [&](int m) {
        switch (m) {
          case 0: return h_vertex(i, j);
          case 1: return v_vertex(i + 1, j);
          case 2: return h_vertex(i, j + 1);
          default: return v_vertex(i, j);
        }
      };
      bool forward = true;
      if (code == 5 || code == 10) {
        const double mean = 0.25 * (value(i, j) + value(i + 1, j) + value(i + 1, j + 1) + value(i, j + 1));
        forward = mean >= isovalue_hu;
      }
      for (int m = 0; m < 4; ++m) {
        if (!(in[m] && !in[(m + 1) % 4])) continue;
        for (int s = 1; s < 4; ++s) {
          const int e = forward ? (m + s) % 4 : (m + 4 - s) % 4;
          if (!in[e] && in[(e + 1) % 4]) {
            next[static_cast<std::size_t>(edge_vertex(m))] = edge_vertex(e);
            break;
          }
        }
      }
    }
  }

  // Loops.
  std::vector<std::int32_t> contour_of(pos.size(), -1);
  for (std::size_t v0 = 0; v0 < pos.size(); ++v0) {
    if (contour_of[v0] >= 0) continue;
    const auto c = static_cast<std::int32_t>(out.contours.size());
    if (static_cast<int>(out.contours.size()) >= max_contours)
      throw InvalidInputError(fmt::format(
          "contour tiling: slice k = {} breaks into more than {} contours (at least {} found); the mask is too "
          "fragmented there; raise {} or clean the mask (min_island_mm3, open/close)",
          k, max_contours, out.contours.size() + 1, option_name));
    SliceContour contour;
    std::size_t v = v0;
    while (contour_of[v] < 0) {
      contour_of[v] = c;
      contour.points.push_back(pos[v]);
      v = static_cast<std::size_t>(next[v]);
    }
    double a = 0.0;
    contour.lo = contour.hi = contour.points[0];
    for (std::size_t p = 0; p < contour.points.size(); ++p) {
      const glm::dvec2& q = contour.points[p];
      const glm::dvec2& r = contour.points[(p + 1) % contour.points.size()];
      a += q.x * r.y - r.x * q.y;
      contour.lo = glm::min(contour.lo, q);
      contour.hi = glm::max(contour.hi, q);
    }
    contour.signed_area = 0.5 * a;
    out.contours.push_back(std::move(contour));
  }

  // Owners and nesting, row by row: the row y = j meets contours exactly at its horizontal-edge vertices.
  // Contours are simple and nested, so a stack of the contours entered so far gives the innermost one.
  out.owner.assign(static_cast<std::size_t>(nx * ny), -1);
  std::vector<std::int32_t> stack;
  std::vector<char> parent_known(out.contours.size(), 0);
  for (std::int64_t j = 0; j < ny; ++j) {
    stack.clear();
    for (std::int64_t i = 0; i < nx; ++i) {
      const std::int32_t v = hv[static_cast<std::size_t>(j * (nx + 1) + i)];  // edge (i-1, j)-(i, j)
      if (v >= 0) {
        const std::int32_t c = contour_of[static_cast<std::size_t>(v)];
        if (!stack.empty() && stack.back() == c) {
          stack.pop_back();
        } else {
          if (!parent_known[static_cast<std::size_t>(c)]) {
            out.contours[static_cast<std::size_t>(c)].parent = stack.empty() ? -1 : stack.back();
            parent_known[static_cast<std::size_t>(c)] = 1;
          }
          stack.push_back(c);
        }
      }
      out.owner[static_cast<std::size_t>(j * nx + i)] = stack.empty() ? -1 : stack.back();
    }
  }
  return out;
}

}  // namespace ivorybill::surface
