#include "volume/bone_cavity_fill.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/connected_components.h"
#include "volume/distance_transform.h"
#include "volume/fill_holes.h"

namespace ivorybill::volume {

std::string BoneCavityFillOptions::validate() const {
  if (!std::isfinite(max_gap_mm) || max_gap_mm < 0.0 || max_gap_mm > 100.0)
    return fmt::format("max_gap_mm = {} is outside [0, 100] mm", max_gap_mm);
  if (!std::isfinite(min_enclosure) || min_enclosure < 0.0 || min_enclosure > 1.0)
    return fmt::format("min_enclosure = {} is outside [0, 1]", min_enclosure);
  return "";
}

nlohmann::json BoneCavityFill::to_json(double voxel_mm3) const {
  return {{"pieces", pieces},
          {"radii_mm", radii_mm},
          {"input_mm3", static_cast<double>(material_voxels) * voxel_mm3},
          {"enclosed_filled_mm3", static_cast<double>(enclosed_voxels) * voxel_mm3},
          {"perforated_filled_mm3", static_cast<double>(perforated_voxels) * voxel_mm3},
          {"cavities_accepted", cavities_accepted},
          {"cavities_rejected", cavities_rejected}};
}

namespace {

// One piece of the mask on its own grid: the piece's bounding box grown by a margin that holds the largest
// ball outside it, so the grid's border is exterior at every radius. The grid may reach beyond the mask's.
struct PieceGrid {
  LabelMap piece;                    // 1 on the piece's voxels
  std::array<std::int64_t, 3> lo{};  // the grid's first voxel in the mask's index
};

PieceGrid piece_grid(const LabelMap& mask, const std::vector<std::size_t>& voxels,
                     const std::array<std::int64_t, 3>& margin) {
  const ImageGeometry& g = mask.geometry;
  std::array<std::int64_t, 3> lo{g.dims[0], g.dims[1], g.dims[2]}, hi{-1, -1, -1};
  const std::int64_t ni = g.dims[0], nj = g.dims[1];
  for (const std::size_t v : voxels) {
    const auto s = static_cast<std::int64_t>(v);
    const std::array<std::int64_t, 3> ijk{s % ni, (s / ni) % nj, s / (ni * nj)};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], ijk[a]), hi[a] = std::max(hi[a], ijk[a]);
  }
  PieceGrid p;
  p.piece.geometry = g;
  for (int a = 0; a < 3; ++a) {
    p.lo[a] = lo[a] - margin[a];
    p.piece.geometry.dims[a] = hi[a] - lo[a] + 1 + 2 * margin[a];
  }
  p.piece.geometry.origin = g.index_to_physical(glm::dvec3(p.lo[0], p.lo[1], p.lo[2]));
  p.piece.voxels.assign(static_cast<std::size_t>(p.piece.geometry.voxel_count()), 0);
  const std::int64_t li = p.piece.geometry.dims[0], lj = p.piece.geometry.dims[1];
  for (const std::size_t v : voxels) {
    const auto s = static_cast<std::int64_t>(v);
    const std::int64_t i = s % ni - p.lo[0], j = (s / ni) % nj - p.lo[1], k = s / (ni * nj) - p.lo[2];
    p.piece.voxels[static_cast<std::size_t>((k * lj + j) * li + i)] = 1;
  }
  return p;
}

LabelMap like(const LabelMap& grid) {
  LabelMap m;
  m.geometry = grid.geometry;
  m.voxels.assign(grid.voxels.size(), 0);
  return m;
}

struct RadiusOutcome {
  int accepted = 0, rejected = 0;
};

// The masks of one radius on a piece's grid, reused from radius to radius: a fresh set each time costs about as
// much in page faults as the work on it.
struct RadiusMasks {
  explicit RadiusMasks(const LabelMap& piece)
      : centres(like(piece)), outside_centres(like(piece)), exterior(like(piece)), leftover(like(piece)) {}
  LabelMap centres, outside_centres, exterior, leftover;
};

// Step 2 at one radius: marks the accepted cavity voxels of the piece in `cavity`. `piece_box`: the piece's
// bounding box on its grid.
RadiusOutcome cavities_at_radius(const LabelMap& piece, const IndexBox& piece_box,
                                 const std::vector<float>& d2_to_piece, double radius_mm, double min_enclosure,
                                 RadiusMasks& m, LabelMap& cavity) {
  const ImageGeometry& g = piece.geometry;
  const float r2 = static_cast<float>(radius_mm * radius_mm);
  const std::size_t n = piece.voxels.size();
  // Ball centres (background farther than r from the piece) and, among them, the ones reachable from outside.
  for (std::size_t v = 0; v < n; ++v) m.centres.voxels[v] = d2_to_piece[v] > r2;
  const RunLabelling centre_runs = label_runs(m.centres, true, Connectivity::faces6);
  const std::vector<std::uint8_t> outside_component = border_components(centre_runs);
  // A cavity candidate holds a ball centre that cannot get out (an outside centre is exterior itself). Without
  // one there is nothing to find at this radius, and the distance transform below, most of the cost, is skipped.
  if (std::all_of(outside_component.begin(), outside_component.end(), [](std::uint8_t o) { return o != 0; })) return {};
  std::fill(m.outside_centres.voxels.begin(), m.outside_centres.voxels.end(), std::uint8_t{0});
  paint_components(centre_runs, outside_component, 1, m.outside_centres.voxels);
  // The exterior at scale r: every voxel within r of an outside ball centre. Its distance transform runs over
  // the piece's box grown by 2 r and two voxels only. A voxel beyond that box is farther than r from the piece
  // along one axis, as is every voxel from it to the grid's border along that axis: it is an outside centre,
  // exterior itself. A voxel in the box within r of one beyond it lies farther than r from the piece along that
  // axis too, so it is an outside centre of the box, at distance 0. Sites beyond the box change nothing.
  IndexBox box;
  for (int a = 0; a < 3; ++a) {
    const auto reach = static_cast<std::int64_t>(std::ceil(2.0 * radius_mm / g.spacing[a])) + 2;
    box.lo[a] = std::max<std::int64_t>(0, piece_box.lo[a] - reach);
    box.hi[a] = std::min<std::int64_t>(g.dims[a], piece_box.hi[a] + reach);
  }
  const std::vector<float> d2_to_outside =
      squared_distance_mm2(m.outside_centres, DistanceSites::foreground, box, BeyondBox::no_sites);
  std::fill(m.exterior.voxels.begin(), m.exterior.voxels.end(), std::uint8_t{1});
  const std::int64_t bi = box.hi[0] - box.lo[0], bj = box.hi[1] - box.lo[1];
  for (std::int64_t k = box.lo[2]; k < box.hi[2]; ++k)
    for (std::int64_t j = box.lo[1]; j < box.hi[1]; ++j)
      for (std::int64_t i = box.lo[0]; i < box.hi[0]; ++i)
        m.exterior.voxels[g.linear_index(i, j, k)] =
            d2_to_outside[static_cast<std::size_t>(((k - box.lo[2]) * bj + (j - box.lo[1])) * bi + (i - box.lo[0]))] <=
            r2;
  for (std::size_t v = 0; v < n; ++v) m.leftover.voxels[v] = !piece.voxels[v] && !m.exterior.voxels[v];
  // Per leftover component: whether it holds a ball centre, and its boundary faces to the piece and to the
  // exterior. Counted run by run; a face between two voxels of a run is between leftover voxels and counts neither.
  const RunLabelling left = label_runs(m.leftover, true, Connectivity::faces6);
  const std::size_t count = left.component_count;
  std::vector<std::uint8_t> has_centre(count, 0);
  std::vector<std::int64_t> faces_bone(count, 0), faces_open(count, 0);
  const std::int64_t ni = left.ni, nj = left.nj, nk = left.nk;
  for (std::int64_t row = 0; row < nj * nk; ++row) {
    const std::int64_t j = row % nj, k = row / nj;
    for (std::int64_t r = left.row_first[row]; r < left.row_first[row + 1]; ++r) {
      const std::size_t c = left.component[r];
      auto face = [&](std::size_t w) {
        if (piece.voxels[w])
          ++faces_bone[c];
        else if (m.exterior.voxels[w])
          ++faces_open[c];
      };
      const std::int64_t i0 = left.runs[r].i0, i1 = left.runs[r].i1;
      const auto first = static_cast<std::size_t>(row * ni + i0);
      if (i0 > 0) face(first - 1);
      if (i1 < ni) face(first + static_cast<std::size_t>(i1 - i0));
      for (std::int64_t i = i0; i < i1; ++i) {
        const auto v = static_cast<std::size_t>(row * ni + i);
        if (m.centres.voxels[v]) has_centre[c] = 1;
        const auto row_step = static_cast<std::size_t>(ni), slice_step = static_cast<std::size_t>(ni * nj);
        if (j > 0) face(v - row_step);
        if (j < nj - 1) face(v + row_step);
        if (k > 0) face(v - slice_step);
        if (k < nk - 1) face(v + slice_step);
      }
    }
  }
  RadiusOutcome out;
  std::vector<std::uint8_t> accept(count, 0);
  for (std::size_t c = 0; c < count; ++c) {
    if (!has_centre[c]) continue;  // a crevice: no ball fits in it
    const double total = static_cast<double>(faces_bone[c] + faces_open[c]);
    const double enclosure = total > 0 ? static_cast<double>(faces_bone[c]) / total : 1.0;
    if (enclosure >= min_enclosure)
      accept[c] = 1, ++out.accepted;
    else
      ++out.rejected;
  }
  paint_components(left, accept, 1, cavity.voxels);
  return out;
}

// The ball radii: from one voxel (the smallest spacing; a ball that narrow bridges a single missing voxel
// across the finest axis) up to max_gap_mm / 2, each 1.4 times the one before, the last one exactly half the gap.
std::vector<double> ball_radii(const glm::dvec3& spacing, double max_gap_mm) {
  std::vector<double> radii;
  const double first = std::min({spacing.x, spacing.y, spacing.z});
  const double last = 0.5 * max_gap_mm;
  for (double r = first; r < last * 0.999; r *= 1.4) radii.push_back(r);
  if (last >= first) radii.push_back(last);
  return radii;
}

}  // namespace

BoneCavityFill fill_bone_cavities(const LabelMap& material, const BoneCavityFillOptions& o,
                                  const ProgressCallback& progress) {
  if (const std::string e = o.validate(); !e.empty()) throw ConfigError("bone cavity fill: " + e);
  const ImageGeometry& g = material.geometry;
  BoneCavityFill r;
  r.radii_mm = ball_radii(g.spacing, o.max_gap_mm);
  r.solid.geometry = g;
  r.solid.voxels.resize(material.voxels.size());
  for (std::size_t v = 0; v < material.voxels.size(); ++v) {
    r.solid.voxels[v] = material.voxels[v];
    r.material_voxels += material.voxels[v] != 0;
  }
  if (r.material_voxels == 0) throw InvalidInputError("bone cavity fill: the bone mask has no voxels");
  const RunLabelling pieces = label_runs(material, true, Connectivity::full26, sub_progress(progress, 0.0, 0.05));
  r.pieces = static_cast<int>(pieces.component_count);
  const std::vector<std::vector<std::size_t>> voxels =
      component_voxels(pieces, std::vector<std::uint8_t>(pieces.component_count, 1));
  const double largest_radius = r.radii_mm.empty() ? 0.0 : r.radii_mm.back();
  std::array<std::int64_t, 3> margin{};
  for (int a = 0; a < 3; ++a) margin[a] = static_cast<std::int64_t>(std::ceil(largest_radius / g.spacing[a])) + 2;
  std::int64_t done_voxels = 0;
  for (std::size_t c = 0; c < voxels.size(); ++c) {
    PieceGrid p = piece_grid(material, voxels[c], margin);
    const LabelMap& piece = p.piece;
    LabelMap enclosed = piece;
    fill_holes(enclosed);
    LabelMap cavity = like(piece);
    if (!r.radii_mm.empty()) {
      const std::vector<float> d2 = squared_distance_mm2(piece, DistanceSites::foreground,
                                                         IndexBox{{0, 0, 0}, piece.geometry.dims}, BeyondBox::no_sites);
      RadiusMasks masks(piece);
      IndexBox piece_box;
      for (int a = 0; a < 3; ++a) piece_box.lo[a] = margin[a], piece_box.hi[a] = piece.geometry.dims[a] - margin[a];
      for (const double radius : r.radii_mm) {
        const RadiusOutcome out = cavities_at_radius(piece, piece_box, d2, radius, o.min_enclosure, masks, cavity);
        r.cavities_accepted += out.accepted;
        r.cavities_rejected += out.rejected;
      }
    }
    // Back onto the mask's grid; voxels of other pieces keep their material value.
    const ImageGeometry& lg = piece.geometry;
    for (std::int64_t k = 0; k < lg.dims[2]; ++k)
      for (std::int64_t j = 0; j < lg.dims[1]; ++j)
        for (std::int64_t i = 0; i < lg.dims[0]; ++i) {
          const std::size_t lv = lg.linear_index(i, j, k);
          const bool hole = enclosed.voxels[lv] && !piece.voxels[lv];
          if (!hole && !cavity.voxels[lv]) continue;
          const std::int64_t x = i + p.lo[0], y = j + p.lo[1], z = k + p.lo[2];
          if (x < 0 || y < 0 || z < 0 || x >= g.dims[0] || y >= g.dims[1] || z >= g.dims[2]) continue;
          std::uint8_t& out = r.solid.voxels[g.linear_index(x, y, z)];
          if (out != 0) continue;
          out = kBoneInterior;
          if (hole)
            ++r.enclosed_voxels;
          else
            ++r.perforated_voxels;
        }
    done_voxels += static_cast<std::int64_t>(voxels[c].size());
    report_progress(progress, "bone cavities",
                    0.05 + 0.95 * static_cast<double>(done_voxels) / static_cast<double>(r.material_voxels));
  }
  return r;
}

}  // namespace ivorybill::volume
