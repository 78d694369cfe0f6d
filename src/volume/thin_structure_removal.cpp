#include "volume/thin_structure_removal.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/local_thickness.h"

namespace ivorybill::volume {

double resolvable_thickness_mm(const ImageGeometry& grid) {
  return 0.05 * std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
}

std::string ThinStructureOptions::validate(const ImageGeometry* grid) const {
  const double cap = 0.8 * 2 * window_mm;  // the window must see past the limit and the blur around it
  if (!std::isfinite(window_mm) || window_mm <= 0 || window_mm > 100)
    return fmt::format("window_mm is {} mm; it must lie in (0, 100] mm", window_mm);
  if (!std::isfinite(min_thickness_mm) || min_thickness_mm <= 0)
    return fmt::format("min_thickness_mm is {} mm; it must be a positive length", min_thickness_mm);
  if (min_thickness_mm > cap)
    return fmt::format("min_thickness_mm is {} mm; with window_mm {} mm it can be at most {} mm (1.6 × window); "
                       "raise window_mm for thicker limits", min_thickness_mm, window_mm, cap);
  if (grid && min_thickness_mm < resolvable_thickness_mm(*grid))
    return fmt::format("min_thickness_mm is {} mm, below the {:.3f} mm this grid resolves (5% of its smallest "
                       "voxel spacing, {:.3f} mm): a limit that thin selects noise", min_thickness_mm,
                       resolvable_thickness_mm(*grid),
                       std::min({grid->spacing.x, grid->spacing.y, grid->spacing.z}));
  if (!std::isfinite(rod_max_thickness_mm) || rod_max_thickness_mm < 0 || rod_max_thickness_mm > cap)
    return fmt::format("rod_max_thickness_mm is {} mm; it must lie in [0, {}] mm (1.6 × window_mm)", rod_max_thickness_mm, cap);
  if (!std::isfinite(grow_max_thickness_mm) || grow_max_thickness_mm < 0 || grow_max_thickness_mm > cap)
    return fmt::format("grow_max_thickness_mm is {} mm; it must lie in [0, {}] mm (1.6 × window_mm)", grow_max_thickness_mm, cap);
  if (!(low_fill_fraction >= 0 && low_fill_fraction < 1))
    return fmt::format("low_fill_fraction is {}; it must lie in [0, 1)", low_fill_fraction);
  if (seed_min_neighbours < 0 || seed_min_neighbours > 26)
    return fmt::format("seed_min_neighbours is {}; it must lie in [0, 26]", seed_min_neighbours);
  if (!std::isfinite(min_island_mm3) || min_island_mm3 < 0)
    return fmt::format("min_island_mm3 is {}; it must be >= 0 mm3", min_island_mm3);
  if (!std::isfinite(air_hu) || !std::isfinite(tissue_hu) || tissue_hu <= air_hu)
    return fmt::format("tissue_hu ({} HU) must lie above air_hu ({} HU)", tissue_hu, air_hu);
  if (!std::isfinite(sheet_max_thickness_mm) || sheet_max_thickness_mm < 0 || sheet_max_thickness_mm > 2 * window_mm)
    return fmt::format("sheet_max_thickness_mm is {} mm; it must lie in [0, {}] mm (2 × window_mm)", sheet_max_thickness_mm, 2 * window_mm);
  if (!std::isfinite(stack_min_thickness_mm) || stack_min_thickness_mm < 0)
    return fmt::format("stack_min_thickness_mm is {} mm; it must be >= 0 mm (0: off)", stack_min_thickness_mm);
  if (!std::isfinite(min_attachment_mm2) || min_attachment_mm2 < 0)
    return fmt::format("min_attachment_mm2 is {} mm2; it must be >= 0 mm2 (0: off)", min_attachment_mm2);
  if (!(max_attached_fraction > 0 && max_attached_fraction <= 1))
    return fmt::format("max_attached_fraction is {}; it must lie in (0, 1]", max_attached_fraction);
  if (!(gap_min_fill_fraction >= 0 && gap_min_fill_fraction < 1))
    return fmt::format("gap_min_fill_fraction is {}; it must lie in [0, 1)", gap_min_fill_fraction);
  if (!(max_removed_fraction > 0 && max_removed_fraction <= 1))
    return fmt::format("max_removed_fraction is {}; it must lie in (0, 1]", max_removed_fraction);
  return "";
}

nlohmann::json ThinStructureResult::to_json() const {
  return {{"removed_voxels", removed_voxels}, {"removed_mm3", removed_mm3},     {"thin_voxels", thin_voxels},
          {"body_seed_voxels", body_seed_voxels}, {"sheet_pass_voxels", sheet_pass_voxels}, {"sheet_pieces", sheet_pieces}, {"added_voxels", added_voxels},       {"island_voxels", island_voxels}, {"islands", islands},
          {"seed_voxels", seed_voxels},       {"boundary_voxels", boundary_voxels},
          {"kept_voxels", kept_voxels},       {"kept_mm3", kept_mm3}};
}

namespace {

// The second pass (see the header, step 5). `qmin` holds the quantised sheet thickness per voxel (255: deep),
// `q_sheet` the code of sheet_max_thickness_mm, `mm_per_code` the code step. Removes the loose pieces from
// `mask`, marks them in `removed`, returns the voxel count and counts the pieces in `pieces`.
std::int64_t remove_loose_sheets(LabelMap& mask, const std::vector<std::uint8_t>& qmin, std::uint8_t q_sheet,
                                 double mm_per_code, const ThinStructureOptions& options, LabelMap& removed,
                                 int& pieces, std::vector<std::uint8_t>& loose) {
  const auto& m = mask.geometry;
  const std::int64_t ni = m.dims[0], nj = m.dims[1], nk = m.dims[2];
  auto sheet = [&](std::size_t n) { return mask.voxels[n] != 0 && qmin[n] < q_sheet; };
  auto for_neighbours = [&](std::int64_t n, auto&& visit) {
    const std::int64_t i = n % ni, j = (n / ni) % nj, k = n / (ni * nj);
    for (int c = -1; c <= 1; ++c)
      for (int b = -1; b <= 1; ++b)
        for (int a = -1; a <= 1; ++a) {
          if (a == 0 && b == 0 && c == 0) continue;
          const std::int64_t x = i + a, y = j + b, z = k + c;
          if (x < 0 || y < 0 || z < 0 || x >= ni || y >= nj || z >= nk) continue;
          visit(m.linear_index(x, y, z));
        }
  };
  // A contact voxel touches the thick body; its share of the piece's voxels tells a surface layer (nearly
  // all contact) from a sheet reaching out; their face area (voxel volume^(2/3) each) is the attachment.
  const double face_mm2 = std::cbrt(m.voxel_volume_mm3()) * std::cbrt(m.voxel_volume_mm3());
  std::vector<std::uint8_t>& seen = loose;  // 1 seen, 2 in a loose piece that stays
  seen.assign(mask.voxels.size(), 0);
  std::vector<std::int64_t> piece, stack;
  std::vector<std::uint8_t> codes;
  std::int64_t taken = 0;
  for (std::size_t s0 = 0; s0 < mask.voxels.size(); ++s0) {
    if (seen[s0] || !sheet(s0)) continue;
    piece.clear();
    stack.assign(1, static_cast<std::int64_t>(s0));
    seen[s0] = 1;
    std::int64_t contact = 0;
    while (!stack.empty()) {
      const std::int64_t n = stack.back();
      stack.pop_back();
      piece.push_back(n);
      bool touches = false;
      for_neighbours(n, [&](std::size_t q) {
        if (!mask.voxels[q]) return;
        if (!sheet(q)) {
          touches = true;
          return;
        }
        if (seen[q]) return;
        seen[q] = 1;
        stack.push_back(static_cast<std::int64_t>(q));
      });
      contact += touches;
    }
    const double n_voxels = static_cast<double>(piece.size());
    if (static_cast<double>(contact) >= options.max_attached_fraction * n_voxels) continue;  // a surface layer
    codes.clear();
    for (const std::int64_t n : piece) codes.push_back(qmin[static_cast<std::size_t>(n)]);
    std::nth_element(codes.begin(), codes.begin() + static_cast<std::ptrdiff_t>(codes.size() / 2), codes.end());
    const double median_mm = codes[codes.size() / 2] * mm_per_code;
    const bool stack_of_vanes = options.stack_min_thickness_mm > 0 && median_mm >= options.stack_min_thickness_mm;
    const bool hanging = static_cast<double>(contact) * face_mm2 < options.min_attachment_mm2;
    if (!stack_of_vanes && !hanging) {
      for (const std::int64_t n : piece) seen[static_cast<std::size_t>(n)] = 2;
      continue;
    }
    ++pieces;
    for (const std::int64_t n : piece) {
      mask.voxels[static_cast<std::size_t>(n)] = 0;
      removed.voxels[static_cast<std::size_t>(n)] = 1;
    }
    taken += static_cast<std::int64_t>(piece.size());
  }
  return taken;
}

}  // namespace

ThinStructureResult remove_thin_structures(const Volume& hu, LabelMap& mask, const ThinStructureOptions& options,
                                           const ProgressCallback& progress) {
  if (const std::string why = options.validate(&mask.geometry); !why.empty())
    throw ConfigError("thin-structure removal: " + why);
  std::int64_t before = 0;
  for (auto v : mask.voxels) before += v != 0;
  if (before == 0) throw InvalidInputError("thin-structure removal: the mask has no voxels");

  LocalThicknessOptions lo;
  lo.air_hu = options.air_hu;
  lo.tissue_hu = options.tissue_hu;
  lo.window_mm = options.window_mm;
  // The search mask on the skin mask's grid.
  LabelMap search = mask;
  if (options.low_fill_fraction > 0) {
    const IndexBox box = box_in(hu.geometry, mask.geometry);
    const double low = options.air_hu + options.low_fill_fraction * (options.tissue_hu - options.air_hu);
    const auto& m = mask.geometry;
    for (std::int64_t k = 0; k < m.dims[2]; ++k)
      for (std::int64_t j = 0; j < m.dims[1]; ++j)
        for (std::int64_t i = 0; i < m.dims[0]; ++i) {
          const std::int64_t I = i + box.lo[0], J = j + box.lo[1], K = k + box.lo[2];
          if (I < 0 || J < 0 || K < 0 || I >= hu.geometry.dims[0] || J >= hu.geometry.dims[1] || K >= hu.geometry.dims[2])
            continue;
          std::uint8_t& v = search.voxels[m.linear_index(i, j, k)];
          v = (v != 0 || hu.voxels[hu.geometry.linear_index(I, J, K)] >= low) ? 1 : 0;
        }
  }
  const LocalThickness lt = local_thickness(hu, search, lo, sub_progress(progress, 0.0, 0.7));

  ThinStructureResult r;
  r.boundary_voxels = static_cast<std::int64_t>(lt.samples.size());
  // Per voxel of the search mask: 0 not in it, 1 body-only (thick), 2 candidate, 3 seed.
  const auto& m = mask.geometry;
  const std::int64_t ni = m.dims[0], nj = m.dims[1], nk = m.dims[2];
  // Thickness per search voxel, quantised to 1/255 of the cap 2 × window (deep voxels get the cap).
  const double cap = 2 * options.window_mm;
  auto quantise = [&](double t) { return static_cast<std::uint8_t>(std::clamp(std::lround(t / cap * 255.0), 0L, 255L)); };
  std::vector<std::uint8_t> qmin(mask.voxels.size(), 0), qcross(mask.voxels.size(), 0);
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (search.voxels[n]) qmin[n] = qcross[n] = 255;
  // Measured voxels get codes up to 254; 255 marks the unmeasured (deep) ones.
  for (const auto& s : lt.samples) {
    const auto n = static_cast<std::size_t>(s.index);
    qmin[n] = std::min<std::uint8_t>(254, quantise(s.min_mm));
    qcross[n] = quantise(s.cross_mm);
  }
  const std::uint8_t q_min_thickness = quantise(options.min_thickness_mm);
  const std::uint8_t q_grow = quantise(options.grow_max_thickness_mm);
  const std::uint8_t q_rod = quantise(options.rod_max_thickness_mm);
  // Solid sheets a little thicker than the limit (the patagium; also a rachis with its vanes).
  auto solid_sheet = [&](std::size_t q) {
    return qmin[q] >= q_min_thickness && qmin[q] < q_grow && qcross[q] >= q_rod;
  };
  std::vector<std::uint8_t> kind(mask.voxels.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nk), [&](const tbb::blocked_range<std::int64_t>& rk) {
    for (std::int64_t k = rk.begin(); k != rk.end(); ++k)
      for (std::int64_t j = 0; j < nj; ++j)
        for (std::int64_t i = 0; i < ni; ++i) {
          const std::size_t n = m.linear_index(i, j, k);
          if (!search.voxels[n]) continue;
          kind[n] = 1;
          if (qmin[n] == 255) continue;
          // A seed must stay thin when it takes the thickness of the thickest search voxel among its 26
          // neighbours: in the blur halo beside a sheet a line along the sheet sees only the halo's low fill
          // and reads thin, while the sheet voxel next to it has the sheet's thickness. Voxels inside a vane
          // stay thin (all their neighbours in the search mask are vane). Growth uses the voxel's own value.
          std::uint8_t inherited = qmin[n];
          if (qmin[n] < q_min_thickness && options.inherit_neighbour_thickness)
            for (int c = -1; c <= 1; ++c)
              for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a) {
                  const std::int64_t x = i + a, y = j + b, z = k + c;
                  if (x < 0 || y < 0 || z < 0 || x >= ni || y >= nj || z >= nk) continue;
                  const std::size_t q = m.linear_index(x, y, z);
                  if (search.voxels[q]) inherited = std::max(inherited, qmin[q]);
                }
          if (inherited < q_min_thickness)
            kind[n] = 3;
          else if (qmin[n] < q_grow || qcross[n] < q_rod)
            kind[n] = 2;
        }
  });
  std::vector<std::uint8_t>().swap(search.voxels);  // kind holds it from here on
  // Front labels: 0 none, 1 body, 2 feather. Body seeds: mask voxels not near the boundary (not sampled).
  std::vector<std::uint8_t> front(mask.voxels.size(), 0);
  std::vector<std::int64_t> body_queue, feather_queue;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (mask.voxels[n] && qmin[n] == 255) {
      front[n] = 1;
      body_queue.push_back(static_cast<std::int64_t>(n));
    }
  for (std::int64_t k = 0; k < nk; ++k)
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        const std::size_t n = m.linear_index(i, j, k);
        if (kind[n] != 3 || front[n]) continue;
        int count = 0;
        bool rim = false;
        for (int c = -1; c <= 1; ++c)
          for (int b = -1; b <= 1; ++b)
            for (int a = -1; a <= 1; ++a) {
              if (a == 0 && b == 0 && c == 0) continue;
              const std::int64_t x = i + a, y = j + b, z = k + c;
              if (x < 0 || y < 0 || z < 0 || x >= ni || y >= nj || z >= nk) continue;
              count += kind[m.linear_index(x, y, z)] == 3;
              rim = rim || solid_sheet(m.linear_index(x, y, z));
            }
        if (count >= options.seed_min_neighbours && !(rim && options.exclude_rim_seeds)) {
          front[n] = 2;
          feather_queue.push_back(static_cast<std::int64_t>(n));
          ++r.seed_voxels;
        }
      }
  r.body_seed_voxels = static_cast<std::int64_t>(body_queue.size());
  report_progress(progress, "thin-structure removal: growing", 0.75);
  auto for_neighbours = [&](std::int64_t n, auto&& visit) {
    const std::int64_t i = n % ni, j = (n / ni) % nj, k = n / (ni * nj);
    for (int c = -1; c <= 1; ++c)
      for (int b = -1; b <= 1; ++b)
        for (int a = -1; a <= 1; ++a) {
          const std::int64_t x = i + a, y = j + b, z = k + c;
          if (x < 0 || y < 0 || z < 0 || x >= ni || y >= nj || z >= nk) continue;
          visit(m.linear_index(x, y, z));
        }
  };
  // Steps from the deep body through the search mask: thick voxels within protect_steps of it are the
  // body's surface shell, which the feather front may not take; thicker feather stacks farther out it may.
  const double min_spacing = std::min({m.spacing.x, m.spacing.y, m.spacing.z});
  const int protect_steps = static_cast<int>(std::ceil((options.window_mm + min_spacing) / min_spacing));
  std::vector<std::uint8_t> body_steps(mask.voxels.size(), 255);
  {
    std::vector<std::int64_t> queue = body_queue, next;
    for (const std::int64_t n : queue) body_steps[static_cast<std::size_t>(n)] = 0;
    for (int step = 1; step <= protect_steps && !queue.empty(); ++step) {
      next.clear();
      for (const std::int64_t n : queue)
        for_neighbours(n, [&](std::size_t q) {
          if (kind[q] == 0 || body_steps[q] != 255) return;
          body_steps[q] = static_cast<std::uint8_t>(step);
          next.push_back(static_cast<std::int64_t>(q));
        });
      queue.swap(next);
    }
  }
  // First arrival of two fronts (Dijkstra with small integer costs in bucket queues): the body pays 1 per
  // step everywhere in the search mask; the feather front pays 1 per step in thin and candidate voxels,
  // feather_sheet_cost in solid-sheet voxels (a rachis band is crossed, a wide patagium is not reached
  // before the body reaches it) and may not enter the body's surface shell. Ties go to the body.
  const int sheet_cost = std::max(1, options.feather_sheet_cost);
  std::vector<std::uint16_t> tentative(mask.voxels.size(), 0xFFFF);
  std::vector<std::uint8_t> tentative_label(mask.voxels.size(), 0);
  std::vector<std::vector<std::int64_t>> buckets[2];  // [0] body, [1] feather, by distance
  auto push = [&](std::int64_t n, int d, std::uint8_t label) {
    auto& b = buckets[label - 1];
    if (static_cast<std::size_t>(d) >= b.size()) b.resize(static_cast<std::size_t>(d) + 1);
    b[static_cast<std::size_t>(d)].push_back(n);
    tentative[static_cast<std::size_t>(n)] = static_cast<std::uint16_t>(d);
    tentative_label[static_cast<std::size_t>(n)] = label;
  };
  for (const std::int64_t n : body_queue) push(n, 0, 1);
  for (const std::int64_t n : feather_queue) push(n, 0, 2);
  std::fill(front.begin(), front.end(), 0);
  for (std::size_t d = 0; d < std::max(buckets[0].size(), buckets[1].size()); ++d)
    for (std::uint8_t label : {std::uint8_t{1}, std::uint8_t{2}}) {
      auto& b = buckets[label - 1];
      if (d >= b.size()) continue;
      for (std::size_t e = 0; e < b[d].size(); ++e) {
        const std::int64_t n = b[d][e];
        const auto un = static_cast<std::size_t>(n);
        if (front[un] || tentative[un] != d || tentative_label[un] != label) continue;
        front[un] = label;
        for_neighbours(n, [&](std::size_t q) {
          if (front[q] || kind[q] == 0) return;
          int cost = 1;
          if (label == 2) {
            if (kind[q] == 1 && body_steps[q] != 255) return;
            if (solid_sheet(q)) cost = sheet_cost;
          }
          const int nd = static_cast<int>(d) + cost;
          if (nd >= 0xFFFF) return;
          if (nd < tentative[q] || (nd == tentative[q] && label == 1 && tentative_label[q] == 2))
            push(static_cast<std::int64_t>(q), nd, label);
        });
      }
      std::vector<std::int64_t>().swap(b[d]);
    }
  r.removed.geometry = mask.geometry;
  r.removed.voxels.assign(mask.voxels.size(), 0);
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (mask.voxels[n] && front[n] == 2) {
      r.removed.voxels[n] = 1;
      ++r.thin_voxels;
    }
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    mask.voxels[n] = (mask.voxels[n] != 0 && r.removed.voxels[n] == 0) ? 1 : 0;

  const double voxel_mm3 = mask.geometry.voxel_volume_mm3();
  auto fail_too_much = [&](std::int64_t kept) {
    throw InvalidInputError(fmt::format(
        "thin-structure removal: min_thickness_mm {} mm would remove {:.1f}% of the mask ({:.0f} of {:.0f} mm3), "
        "more than max_removed_fraction {:.0f}%: the limit is as thick as the body itself; use a limit below the "
        "body's thinnest wanted part (the patagium is ~1.2 mm; feather vanes ~0.3 mm)",
        options.min_thickness_mm, 100.0 * static_cast<double>(before - kept) / static_cast<double>(before),
        static_cast<double>(before - kept) * voxel_mm3, static_cast<double>(before) * voxel_mm3,
        100 * options.max_removed_fraction));
  };
  std::vector<std::uint8_t> loose;  // second pass: 2 on the loose sheet pieces that stay
  if (options.second_pass) {
    report_progress(progress, "thin-structure removal: sheets left", 0.85);
    r.sheet_pass_voxels = remove_loose_sheets(mask, qmin, quantise(options.sheet_max_thickness_mm), cap / 255.0, options,
                                              r.removed, r.sheet_pieces, loose);
    r.thin_voxels += r.sheet_pass_voxels;
  }
  if (options.fill_sheet_gaps && !loose.empty()) {
    // Sheet voxels the threshold missed (a 1.2 mm sheet in 1.667 mm slices falls below it where it lies
    // between two voxel centres): a search voxel the body front took, beside a loose sheet piece that
    // stays, as thin as a sheet, above gap_min_fill_fraction and the HU maximum along its sheet normal (of
    // the two voxels a sheet straddles, the one whose centre is nearer its mid-plane). Body-surface layers
    // are not loose pieces, so their blur halo is not added.
    const std::uint8_t q_sheet = quantise(options.sheet_max_thickness_mm);
    const auto directions = thickness_directions();
    const IndexBox hu_box = box_in(hu.geometry, m);
    auto hu_at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      const std::int64_t I = x + hu_box.lo[0], J = y + hu_box.lo[1], K = z + hu_box.lo[2];
      if (I < 0 || J < 0 || K < 0 || I >= hu.geometry.dims[0] || J >= hu.geometry.dims[1] || K >= hu.geometry.dims[2])
        return options.air_hu;
      return static_cast<double>(hu.voxels[hu.geometry.linear_index(I, J, K)]);
    };
    auto loose_sheet = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      if (x < 0 || y < 0 || z < 0 || x >= ni || y >= nj || z >= nk) return false;
      const std::size_t q = m.linear_index(x, y, z);
      return mask.voxels[q] != 0 && loose[q] == 2;
    };
    const double min_hu = options.air_hu + options.gap_min_fill_fraction * (options.tissue_hu - options.air_hu);
    std::vector<std::size_t> added;
    for (const auto& t : lt.samples) {  // search voxels near its boundary, with their sheet normal
      const auto n = static_cast<std::size_t>(t.index);
      if (mask.voxels[n] || front[n] != 1 || qmin[n] < q_min_thickness || qmin[n] >= q_sheet) continue;
      const std::int64_t i = t.index % ni, j = (t.index / ni) % nj, k = t.index / (ni * nj);
      bool touches = false;
      for (int c = -1; c <= 1 && !touches; ++c)
        for (int b = -1; b <= 1 && !touches; ++b)
          for (int a = -1; a <= 1 && !touches; ++a) touches = (a || b || c) && loose_sheet(i + a, j + b, k + c);
      if (!touches) continue;
      const auto& d = directions[t.direction];
      const double here = hu_at(i, j, k);
      if (here >= min_hu && here >= hu_at(i + d[0], j + d[1], k + d[2]) && here >= hu_at(i - d[0], j - d[1], k - d[2]))
        added.push_back(n);
    }
    for (const std::size_t n : added) mask.voxels[n] = 1;
    r.added_voxels = static_cast<std::int64_t>(added.size());
  }
  std::int64_t left = before - r.thin_voxels;
  if (left == 0 || static_cast<double>(before - left) > options.max_removed_fraction * static_cast<double>(before))
    fail_too_much(left);

  if (options.min_island_mm3 > 0) {
    report_progress(progress, "thin-structure removal: islands", 0.9);
    LabelMap before_islands = mask;
    const IslandRemoval islands = remove_small_components(mask, options.min_island_mm3);
    r.islands = islands.removed;
    for (std::size_t n = 0; n < mask.voxels.size(); ++n)
      if (before_islands.voxels[n] && !mask.voxels[n]) {
        r.removed.voxels[n] = 1;
        ++r.island_voxels;
      }
  }
  r.removed_voxels = r.thin_voxels + r.island_voxels;
  r.kept_voxels = before - r.removed_voxels + r.added_voxels;
  if (r.kept_voxels == 0 ||
      static_cast<double>(r.removed_voxels) > options.max_removed_fraction * static_cast<double>(before))
    fail_too_much(r.kept_voxels);
  r.removed_mm3 = static_cast<double>(r.removed_voxels) * voxel_mm3;
  r.kept_mm3 = static_cast<double>(r.kept_voxels) * voxel_mm3;
  report_progress(progress, "thin-structure removal", 1.0);
  return r;
}

}  // namespace ivorybill::volume
