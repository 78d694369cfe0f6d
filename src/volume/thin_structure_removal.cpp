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
#include "volume/voxel_neighbours.h"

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
    return fmt::format(
        "min_thickness_mm is {} mm; with window_mm {} mm it can be at most {} mm (1.6 × window); "
        "raise window_mm for thicker limits",
        min_thickness_mm, window_mm, cap);
  if (grid && min_thickness_mm < resolvable_thickness_mm(*grid))
    return fmt::format(
        "min_thickness_mm is {} mm, below the {:.3f} mm this grid resolves (5% of its smallest "
        "voxel spacing, {:.3f} mm): a limit that thin selects noise",
        min_thickness_mm, resolvable_thickness_mm(*grid),
        std::min({grid->spacing.x, grid->spacing.y, grid->spacing.z}));
  if (!std::isfinite(rod_max_thickness_mm) || rod_max_thickness_mm < 0 || rod_max_thickness_mm > cap)
    return fmt::format("rod_max_thickness_mm is {} mm; it must lie in [0, {}] mm (1.6 × window_mm)",
                       rod_max_thickness_mm, cap);
  if (!std::isfinite(grow_max_thickness_mm) || grow_max_thickness_mm < 0 || grow_max_thickness_mm > cap)
    return fmt::format("grow_max_thickness_mm is {} mm; it must lie in [0, {}] mm (1.6 × window_mm)",
                       grow_max_thickness_mm, cap);
  if (!(low_fill_fraction >= 0 && low_fill_fraction < 1))
    return fmt::format("low_fill_fraction is {}; it must lie in [0, 1)", low_fill_fraction);
  if (seed_min_neighbours < 0 || seed_min_neighbours > 26)
    return fmt::format("seed_min_neighbours is {}; it must lie in [0, 26]", seed_min_neighbours);
  if (!std::isfinite(min_island_mm3) || min_island_mm3 < 0)
    return fmt::format("min_island_mm3 is {}; it must be >= 0 mm3", min_island_mm3);
  if (!std::isfinite(air_hu) || !std::isfinite(tissue_hu) || tissue_hu <= air_hu)
    return fmt::format("tissue_hu ({} HU) must lie above air_hu ({} HU)", tissue_hu, air_hu);
  if (!std::isfinite(sheet_max_thickness_mm) || sheet_max_thickness_mm < 0 || sheet_max_thickness_mm > 2 * window_mm)
    return fmt::format("sheet_max_thickness_mm is {} mm; it must lie in [0, {}] mm (2 × window_mm)",
                       sheet_max_thickness_mm, 2 * window_mm);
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
  return {{"removed_voxels", removed_voxels},
          {"removed_mm3", removed_mm3},
          {"thin_voxels", thin_voxels},
          {"body_seed_voxels", body_seed_voxels},
          {"sheet_pass_voxels", sheet_pass_voxels},
          {"sheet_pieces", sheet_pieces},
          {"shell_layers_peeled", shell_layers_peeled},
          {"added_voxels", added_voxels},
          {"island_voxels", island_voxels},
          {"islands", islands},
          {"seed_voxels", seed_voxels},
          {"boundary_voxels", boundary_voxels},
          {"kept_voxels", kept_voxels},
          {"kept_mm3", kept_mm3}};
}

namespace {

// What a voxel of the search mask may become (steps 2 and 3).
enum class SearchVoxel : std::uint8_t {
  outside,    // not in the search mask
  body_only,  // thick: only the body front takes it
  candidate,  // thin or rod-like: either front may take it
  seed,       // thin even with its neighbours' thickness: may seed the feather front
};

// Which front took a voxel (step 4).
enum class Front : std::uint8_t { none, body, feather };

// The partial-volume thickness per voxel of the search mask, quantised to 1/255 of the cap 2 × window_mm:
// measured voxels get codes up to 254, the unmeasured (deep) ones 255, voxels outside the search mask 0.
struct SheetThickness {
  double cap_mm = 0;
  std::vector<std::uint8_t> qmin, qcross;  // per voxel: the sheet thickness and the cross thickness
  std::uint8_t q_min_thickness = 0, q_grow = 0, q_rod = 0;
  static constexpr std::uint8_t kDeep = 255;

  std::uint8_t quantise(double t_mm) const {
    return static_cast<std::uint8_t>(std::clamp(std::lround(t_mm / cap_mm * 255.0), 0L, 255L));
  }
  double mm_per_code() const { return cap_mm / 255.0; }
  // Solid sheets a little thicker than the limit (the patagium; also a rachis with its vanes).
  bool solid_sheet(std::size_t q) const { return qmin[q] >= q_min_thickness && qmin[q] < q_grow && qcross[q] >= q_rod; }
};

// Step 1: the skin mask plus every voxel of `hu` (on the mask's grid, a crop of hu's) above low_fill_fraction
// of the air–tissue contrast.
LabelMap search_mask(const Volume& hu, const LabelMap& mask, const ThinStructureOptions& options) {
  LabelMap search = mask;
  if (options.low_fill_fraction <= 0) return search;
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
  return search;
}

SheetThickness quantised_thickness(const LocalThickness& lt, const LabelMap& search,
                                   const ThinStructureOptions& options) {
  SheetThickness t;
  t.cap_mm = 2 * options.window_mm;
  t.qmin.assign(search.voxels.size(), 0);
  t.qcross.assign(search.voxels.size(), 0);
  for (std::size_t n = 0; n < search.voxels.size(); ++n)
    if (search.voxels[n]) t.qmin[n] = t.qcross[n] = SheetThickness::kDeep;
  for (const auto& s : lt.samples) {
    const auto n = static_cast<std::size_t>(s.index);
    t.qmin[n] = std::min<std::uint8_t>(SheetThickness::kDeep - 1, t.quantise(s.min_mm));
    t.qcross[n] = t.quantise(s.cross_mm);
  }
  t.q_min_thickness = t.quantise(options.min_thickness_mm);
  t.q_grow = t.quantise(options.grow_max_thickness_mm);
  t.q_rod = t.quantise(options.rod_max_thickness_mm);
  return t;
}

// Steps 2 and 3: what each search voxel may become.
std::vector<SearchVoxel> classify_search_voxels(const LabelMap& search, const SheetThickness& t,
                                                const ThinStructureOptions& options) {
  const auto& m = search.geometry;
  const std::int64_t ni = m.dims[0], nj = m.dims[1], nk = m.dims[2];
  const VoxelNeighbours nb(m, Connectivity::full26);
  std::vector<SearchVoxel> kind(search.voxels.size(), SearchVoxel::outside);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nk), [&](const tbb::blocked_range<std::int64_t>& rk) {
    for (std::int64_t k = rk.begin(); k != rk.end(); ++k)
      for (std::int64_t j = 0; j < nj; ++j)
        for (std::int64_t i = 0; i < ni; ++i) {
          const std::size_t n = m.linear_index(i, j, k);
          if (!search.voxels[n]) continue;
          kind[n] = SearchVoxel::body_only;
          if (t.qmin[n] == SheetThickness::kDeep) continue;
          // A seed must stay thin when it takes the thickness of the thickest search voxel among its 26
          // neighbours: in the blur halo beside a sheet a line along the sheet sees only the halo's low fill
          // and reads thin, while the sheet voxel next to it has the sheet's thickness. Voxels inside a vane
          // stay thin (all their neighbours in the search mask are vane). Growth uses the voxel's own value.
          std::uint8_t inherited = t.qmin[n];
          if (t.qmin[n] < t.q_min_thickness && options.inherit_neighbour_thickness)
            nb.for_each(i, j, k, [&](std::size_t q, std::size_t) {
              if (search.voxels[q]) inherited = std::max(inherited, t.qmin[q]);
            });
          if (inherited < t.q_min_thickness)
            kind[n] = SearchVoxel::seed;
          else if (t.qmin[n] < t.q_grow || t.qcross[n] < t.q_rod)
            kind[n] = SearchVoxel::candidate;
        }
  });
  return kind;
}

// Step 2's seeds of the two fronts, as linear indices in scan order.
struct FrontSeeds {
  std::vector<std::int64_t> body, feather;
};

// Body seeds: mask voxels not near the boundary (not measured). Feather seeds: seed voxels inside a thin
// sheet (at least seed_min_neighbours seed neighbours) that, with exclude_rim_seeds, touch no solid sheet.
FrontSeeds front_seeds(const LabelMap& mask, const std::vector<SearchVoxel>& kind, const SheetThickness& t,
                       const ThinStructureOptions& options) {
  const VoxelNeighbours nb(mask.geometry, Connectivity::full26);
  FrontSeeds s;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) {
    if (mask.voxels[n] && t.qmin[n] == SheetThickness::kDeep) {
      s.body.push_back(static_cast<std::int64_t>(n));
      continue;
    }
    if (kind[n] != SearchVoxel::seed) continue;
    int count = 0;
    bool rim = false;
    nb.for_each(n, [&](std::size_t q, std::size_t) {
      count += kind[q] == SearchVoxel::seed;
      rim = rim || t.solid_sheet(q);
    });
    if (count >= options.seed_min_neighbours && !(rim && options.exclude_rim_seeds))
      s.feather.push_back(static_cast<std::int64_t>(n));
  }
  return s;
}

// Steps from the deep body through the search mask, up to protect_steps (255 beyond): thick voxels within
// them are the body's surface shell, which the feather front may not take; thicker feather stacks farther
// out it may.
std::vector<std::uint8_t> body_shell_steps(const ImageGeometry& grid, const std::vector<SearchVoxel>& kind,
                                           const std::vector<std::int64_t>& body_seeds, int protect_steps) {
  const VoxelNeighbours nb(grid, Connectivity::full26);
  std::vector<std::uint8_t> steps(kind.size(), 255);
  std::vector<std::int64_t> queue = body_seeds, next;
  for (const std::int64_t n : queue) steps[static_cast<std::size_t>(n)] = 0;
  for (int step = 1; step <= protect_steps && !queue.empty(); ++step) {
    next.clear();
    for (const std::int64_t n : queue)
      nb.for_each(static_cast<std::size_t>(n), [&](std::size_t q, std::size_t) {
        if (kind[q] == SearchVoxel::outside || steps[q] != 255) return;
        steps[q] = static_cast<std::uint8_t>(step);
        next.push_back(static_cast<std::int64_t>(q));
      });
    queue.swap(next);
  }
  return steps;
}

// Step 4: first arrival of two fronts (Dijkstra with small integer costs in bucket queues): the body pays 1
// per step everywhere in the search mask; the feather front pays 1 per step in thin and candidate voxels,
// feather_sheet_cost in solid-sheet voxels (a rachis band is crossed, a wide patagium is not reached before
// the body reaches it) and may not enter the body's surface shell. Ties go to the body.
std::vector<Front> grow_fronts(const ImageGeometry& grid, const std::vector<SearchVoxel>& kind, const SheetThickness& t,
                               const std::vector<std::uint8_t>& body_steps, const FrontSeeds& seeds, int sheet_cost) {
  const VoxelNeighbours nb(grid, Connectivity::full26);
  std::vector<Front> front(kind.size(), Front::none);
  std::vector<std::uint16_t> tentative(kind.size(), 0xFFFF);
  std::vector<Front> tentative_front(kind.size(), Front::none);
  std::vector<std::vector<std::int64_t>> buckets[2];  // [0] body, [1] feather, by distance
  auto bucket_of = [&](Front f) -> std::vector<std::vector<std::int64_t>>& {
    return buckets[f == Front::body ? 0 : 1];
  };
  auto push = [&](std::int64_t n, int d, Front f) {
    auto& b = bucket_of(f);
    if (static_cast<std::size_t>(d) >= b.size()) b.resize(static_cast<std::size_t>(d) + 1);
    b[static_cast<std::size_t>(d)].push_back(n);
    tentative[static_cast<std::size_t>(n)] = static_cast<std::uint16_t>(d);
    tentative_front[static_cast<std::size_t>(n)] = f;
  };
  for (const std::int64_t n : seeds.body) push(n, 0, Front::body);
  for (const std::int64_t n : seeds.feather) push(n, 0, Front::feather);
  for (std::size_t d = 0; d < std::max(buckets[0].size(), buckets[1].size()); ++d)
    for (const Front f : {Front::body, Front::feather}) {
      auto& b = bucket_of(f);
      if (d >= b.size()) continue;
      for (std::size_t e = 0; e < b[d].size(); ++e) {
        const auto un = static_cast<std::size_t>(b[d][e]);
        if (front[un] != Front::none || tentative[un] != d || tentative_front[un] != f) continue;
        front[un] = f;
        nb.for_each(un, [&](std::size_t q, std::size_t) {
          if (front[q] != Front::none || kind[q] == SearchVoxel::outside) return;
          int cost = 1;
          if (f == Front::feather) {
            if (kind[q] == SearchVoxel::body_only && body_steps[q] != 255) return;
            if (t.solid_sheet(q)) cost = sheet_cost;
          }
          const int nd = static_cast<int>(d) + cost;
          if (nd >= 0xFFFF) return;
          if (nd < tentative[q] || (nd == tentative[q] && f == Front::body && tentative_front[q] == Front::feather))
            push(static_cast<std::int64_t>(q), nd, f);
        });
      }
      std::vector<std::int64_t>().swap(b[d]);
    }
  return front;
}

// Whole voxel layers of a thick body's surface that read as sheets (step 5). A line tangent to the surface of
// a body of radius R, at depth d below it, crosses a chord of 2 sqrt(2 R d): thinner than
// sheet_max_thickness_mm down to d = sheet_max² / (8 R). With R = window_mm (a part thinner than the window
// has no deep voxels to start the body front; thicker parts have a thinner such layer) that is 0.28 mm at the
// defaults. A layer covered in part (1.04 mm voxels: 27% of the outermost voxels read thin, 0.52 mm: 54%)
// is spotty and joins nothing; a whole one (the thesis scan's 0.26 mm voxels) wraps the arm in a connected
// sheet that joins the patagium to the feather stacks rooted beside it, so it is peeled.
int body_shell_layers(const ImageGeometry& grid, const ThinStructureOptions& options) {
  const double depth_mm = options.sheet_max_thickness_mm * options.sheet_max_thickness_mm / (8.0 * options.window_mm);
  const double spacing = std::min({grid.spacing.x, grid.spacing.y, grid.spacing.z});
  return static_cast<int>(std::floor(depth_mm / spacing + 1e-9));
}

// The sheet normal of measured voxels (the direction of their minimum line integral), by linear index.
class SheetNormals {
 public:
  SheetNormals(const LocalThickness& lt, const ImageGeometry& grid) : samples_(lt.samples), offsets_(offsets_of(grid)) {
    const auto dirs = thickness_directions();
    for (std::size_t q = 0; q < dirs.size(); ++q)
      unit_[q] = glm::normalize(glm::dvec3(dirs[q][0], dirs[q][1], dirs[q][2]) * grid.spacing);
  }
  // |cos| of the angle between voxel n's sheet normal and neighbour offset `offset` (VoxelNeighbours
  // order); 1 when n was not measured (no normal: every side counts as across).
  double abs_cos(std::size_t n, std::size_t offset) const {
    const auto it = std::lower_bound(samples_.begin(), samples_.end(), static_cast<std::int64_t>(n),
                                     [](const ThicknessSample& s, std::int64_t v) { return s.index < v; });
    if (it == samples_.end() || it->index != static_cast<std::int64_t>(n)) return 1.0;
    return std::abs(glm::dot(unit_[it->direction], offsets_[offset]));
  }

 private:
  static std::vector<glm::dvec3> offsets_of(const ImageGeometry& grid) {
    const VoxelNeighbours nb(grid, Connectivity::full26);
    std::vector<glm::dvec3> out;
    for (std::size_t k = 0; k < nb.size(); ++k) {
      const auto& o = nb.offset(k);
      out.push_back(glm::normalize(glm::dvec3(o.di, o.dj, o.dk) * grid.spacing));
    }
    return out;
  }
  const std::vector<ThicknessSample>& samples_;
  std::vector<glm::dvec3> offsets_;  // unit vectors of the 26 neighbour offsets, mm
  std::array<glm::dvec3, 13> unit_{};
};

// Peels `layers` voxel layers off the sheet voxels from the side of the thick body (`body`: the mask voxels
// that are not sheet) and returns
// them: the body's own surface layer, which reads thin along its tangent lines, would otherwise join every
// sheet attached to the body (the patagium, feather stacks rooted in the arm) into one piece. A surface
// voxel's thin direction runs along the surface, so the body lies beside it, within its sheet plane (at
// least 60° from its sheet normal); a sheet lying on the body has the body across its normal instead, and
// is not peeled.
std::vector<std::size_t> peel_body_shell(std::vector<std::uint8_t> body, LabelMap& sheet, int layers,
                                         const VoxelNeighbours& nb, const SheetNormals& normals) {
  constexpr double beside_cos = 0.5;  // cos 60°
  std::vector<std::size_t> peeled;
  for (int layer = 0; layer < layers; ++layer) {
    const std::size_t before = peeled.size();
    for (std::size_t n = 0; n < sheet.voxels.size(); ++n) {
      if (!sheet.voxels[n]) continue;
      bool beside_body = false;
      nb.for_each(n, [&](std::size_t q, std::size_t offset) {
        beside_body = beside_body || (body[q] != 0 && normals.abs_cos(n, offset) <= beside_cos);
      });
      if (beside_body) peeled.push_back(n);
    }
    for (std::size_t e = before; e < peeled.size(); ++e) {
      sheet.voxels[peeled[e]] = 0;
      body[peeled[e]] = 1;  // the next layer is peeled from this one
    }
  }
  return peeled;
}

// What becomes of a sheet voxel in step 5: it goes with its piece, or stays with a loose piece or with a
// surface layer; none: not in a piece (the peeled body surface).
enum class SheetOwner : std::uint8_t { none, goes, loose_stays, surface_stays };

// Gives each peeled voxel the owner of the nearest piece (breadth-first through peeled voxels, at most
// `layers` steps; owners that keep their voxels go first, so they win ties). Peeled voxels no piece
// reaches keep owner 0: they are the body's surface.
void give_back_peeled(std::vector<SheetOwner>& owner, const std::vector<std::size_t>& peeled, int layers,
                      const VoxelNeighbours& nb) {
  if (peeled.empty()) return;
  std::vector<std::uint8_t> is_peeled(owner.size(), 0);
  for (const std::size_t n : peeled) is_peeled[n] = 1;
  // The first frontier: piece voxels beside a peeled voxel, those that keep their voxels first.
  std::vector<std::size_t> frontier, next;
  for (const bool keeping : {true, false})
    for (std::size_t n = 0; n < owner.size(); ++n)
      if (owner[n] != SheetOwner::none && (owner[n] != SheetOwner::goes) == keeping &&
          nb.any_of(n, [&](std::size_t q) { return is_peeled[q] != 0; }))
        frontier.push_back(n);
  for (int step = 0; step < layers && !frontier.empty(); ++step) {
    next.clear();
    for (const std::size_t n : frontier)
      nb.for_each(n, [&](std::size_t q, std::size_t) {
        if (!is_peeled[q] || owner[q] != SheetOwner::none) return;
        owner[q] = owner[n];
        next.push_back(q);
      });
    frontier.swap(next);
  }
}

// Step 5, the second pass: the loose sheet pieces the fronts left. Sheet voxels are mask voxels thinner than
// sheet_max_thickness_mm, less the body's surface layer (peel_body_shell); a piece is a 26-connected
// component of them. Removes the pieces that are stacks of vanes or hang by a root from `mask`, marks them in
// `removed`, counts them in `pieces` and returns their voxel count; `loose_kept` gets 1 on the loose pieces
// that stay (the others 0). The peeled voxels go back to the pieces they were peeled from (the nearest piece
// within as many steps as layers were peeled, through peeled voxels; a piece that stays wins a tie), so a
// stack lying along the arm goes whole, while the arm's surface away from it stays.
std::int64_t remove_loose_sheets(LabelMap& mask, const LocalThickness& lt, const SheetThickness& t,
                                 const ThinStructureOptions& options, LabelMap& removed, int& pieces,
                                 int& layers_peeled, std::vector<std::uint8_t>& loose_kept) {
  const auto& m = mask.geometry;
  const std::uint8_t q_sheet = t.quantise(options.sheet_max_thickness_mm);
  LabelMap sheet;
  sheet.geometry = m;
  sheet.voxels.resize(mask.voxels.size());
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) sheet.voxels[n] = mask.voxels[n] != 0 && t.qmin[n] < q_sheet;
  const VoxelNeighbours nb(m, Connectivity::full26);
  const int layers = options.peel_body_shell ? body_shell_layers(m, options) : 0;
  layers_peeled = layers;
  std::vector<std::size_t> peeled;
  if (layers > 0) {
    std::vector<std::uint8_t> body(mask.voxels.size());
    for (std::size_t n = 0; n < mask.voxels.size(); ++n) body[n] = mask.voxels[n] != 0 && !sheet.voxels[n];
    peeled = peel_body_shell(std::move(body), sheet, layers, nb, SheetNormals(lt, m));
  }
  const RunLabelling runs = label_runs(sheet, true, Connectivity::full26);
  const std::vector<std::vector<std::size_t>> piece_voxels =
      component_voxels(runs, std::vector<std::uint8_t>(runs.component_count, 1));
  // A contact voxel touches the thick body; its share of the piece's voxels tells a surface layer (nearly
  // all contact) from a sheet reaching out; their face area (voxel volume^(2/3) each) is the attachment.
  const double face_mm2 = std::cbrt(m.voxel_volume_mm3()) * std::cbrt(m.voxel_volume_mm3());
  std::vector<SheetOwner> owner(mask.voxels.size(), SheetOwner::none);
  std::vector<std::uint8_t> codes;
  for (const std::vector<std::size_t>& piece : piece_voxels) {
    std::int64_t contact = 0;
    for (const std::size_t n : piece)
      contact += nb.any_of(n, [&](std::size_t q) { return mask.voxels[q] != 0 && !sheet.voxels[q]; });
    const double n_voxels = static_cast<double>(piece.size());
    SheetOwner verdict = SheetOwner::surface_stays;
    if (static_cast<double>(contact) < options.max_attached_fraction * n_voxels) {  // else a surface layer
      codes.clear();
      for (const std::size_t n : piece) codes.push_back(t.qmin[n]);
      std::nth_element(codes.begin(), codes.begin() + static_cast<std::ptrdiff_t>(codes.size() / 2), codes.end());
      const double median_mm = codes[codes.size() / 2] * t.mm_per_code();
      const bool stack_of_vanes = options.stack_min_thickness_mm > 0 && median_mm >= options.stack_min_thickness_mm;
      const bool hanging = static_cast<double>(contact) * face_mm2 < options.min_attachment_mm2;
      verdict = stack_of_vanes || hanging ? SheetOwner::goes : SheetOwner::loose_stays;
      pieces += verdict == SheetOwner::goes;
    }
    for (const std::size_t n : piece) owner[n] = verdict;
  }
  give_back_peeled(owner, peeled, layers, nb);
  loose_kept.assign(mask.voxels.size(), 0);
  std::int64_t taken = 0;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n) {
    if (owner[n] == SheetOwner::loose_stays) loose_kept[n] = 1;
    if (owner[n] != SheetOwner::goes) continue;
    mask.voxels[n] = 0;
    removed.voxels[n] = 1;
    ++taken;
  }
  return taken;
}

// Step 6: sheet voxels the threshold missed (a 1.2 mm sheet in 1.667 mm slices falls below it where it lies
// between two voxel centres): a search voxel the body front took, beside a loose sheet piece that stays, as
// thin as a sheet, above gap_min_fill_fraction and the HU maximum along its sheet normal (of the two voxels a
// sheet straddles, the one whose centre is nearer its mid-plane). Body-surface layers are not loose pieces,
// so their blur halo is not added. Sets them in `mask`; returns how many.
std::int64_t fill_sheet_gaps(const Volume& hu, LabelMap& mask, const LocalThickness& lt, const SheetThickness& t,
                             const std::vector<Front>& front, const std::vector<std::uint8_t>& loose_kept,
                             const ThinStructureOptions& options) {
  const auto& m = mask.geometry;
  const std::int64_t ni = m.dims[0], nj = m.dims[1];
  const std::uint8_t q_sheet = t.quantise(options.sheet_max_thickness_mm);
  const auto directions = thickness_directions();
  const IndexBox hu_box = box_in(hu.geometry, m);
  auto hu_at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    const std::int64_t I = x + hu_box.lo[0], J = y + hu_box.lo[1], K = z + hu_box.lo[2];
    if (I < 0 || J < 0 || K < 0 || I >= hu.geometry.dims[0] || J >= hu.geometry.dims[1] || K >= hu.geometry.dims[2])
      return options.air_hu;
    return static_cast<double>(hu.voxels[hu.geometry.linear_index(I, J, K)]);
  };
  const VoxelNeighbours nb(m, Connectivity::full26);
  const double min_hu = options.air_hu + options.gap_min_fill_fraction * (options.tissue_hu - options.air_hu);
  std::vector<std::size_t> added;
  for (const auto& s : lt.samples) {  // search voxels near its boundary, with their sheet normal
    const auto n = static_cast<std::size_t>(s.index);
    if (mask.voxels[n] || front[n] != Front::body || t.qmin[n] < t.q_min_thickness || t.qmin[n] >= q_sheet) continue;
    if (!nb.any_of(n, [&](std::size_t q) { return mask.voxels[q] != 0 && loose_kept[q]; })) continue;
    const std::int64_t i = s.index % ni, j = (s.index / ni) % nj, k = s.index / (ni * nj);
    const auto& d = directions[s.direction];
    const double here = hu_at(i, j, k);
    if (here >= min_hu && here >= hu_at(i + d[0], j + d[1], k + d[2]) && here >= hu_at(i - d[0], j - d[1], k - d[2]))
      added.push_back(n);
  }
  for (const std::size_t n : added) mask.voxels[n] = 1;
  return static_cast<std::int64_t>(added.size());
}

// Step 7: pieces below min_island_mm3 go; they are marked in r.removed and counted.
void remove_islands(LabelMap& mask, double min_island_mm3, ThinStructureResult& r) {
  LabelMap before_islands = mask;
  const IslandRemoval islands = remove_small_components(mask, min_island_mm3);
  r.islands = islands.removed;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (before_islands.voxels[n] && !mask.voxels[n]) {
      r.removed.voxels[n] = 1;
      ++r.island_voxels;
    }
}

[[noreturn]] void fail_too_much(const ThinStructureOptions& options, std::int64_t before, std::int64_t kept,
                                double voxel_mm3) {
  throw InvalidInputError(fmt::format(
      "thin-structure removal: min_thickness_mm {} mm would remove {:.1f}% of the mask ({:.0f} of {:.0f} mm3), "
      "more than max_removed_fraction {:.0f}%: the limit is as thick as the body itself; use a limit below the "
      "body's thinnest wanted part (the patagium is ~1.2 mm; feather vanes ~0.3 mm)",
      options.min_thickness_mm, 100.0 * static_cast<double>(before - kept) / static_cast<double>(before),
      static_cast<double>(before - kept) * voxel_mm3, static_cast<double>(before) * voxel_mm3,
      100 * options.max_removed_fraction));
}

}  // namespace

ThinStructureResult remove_thin_structures(const Volume& hu, LabelMap& mask, const ThinStructureOptions& options,
                                           const ProgressCallback& progress) {
  if (const std::string why = options.validate(&mask.geometry); !why.empty())
    throw ConfigError("thin-structure removal: " + why);
  std::int64_t before = 0;
  for (auto v : mask.voxels) before += v != 0;
  if (before == 0) throw InvalidInputError("thin-structure removal: the mask has no voxels");
  const auto& m = mask.geometry;
  const double voxel_mm3 = m.voxel_volume_mm3();

  // Steps 1-3: the search mask, its thickness, what each voxel may become and the fronts' seeds.
  LocalThicknessOptions lo;
  lo.air_hu = options.air_hu;
  lo.tissue_hu = options.tissue_hu;
  lo.window_mm = options.window_mm;
  LabelMap search = search_mask(hu, mask, options);
  const LocalThickness lt = local_thickness(hu, search, lo, sub_progress(progress, 0.0, 0.7));
  ThinStructureResult r;
  r.boundary_voxels = static_cast<std::int64_t>(lt.samples.size());
  const SheetThickness thickness = quantised_thickness(lt, search, options);
  const std::vector<SearchVoxel> kind = classify_search_voxels(search, thickness, options);
  std::vector<std::uint8_t>().swap(search.voxels);  // kind holds it from here on
  const FrontSeeds seeds = front_seeds(mask, kind, thickness, options);
  r.seed_voxels = static_cast<std::int64_t>(seeds.feather.size());
  r.body_seed_voxels = static_cast<std::int64_t>(seeds.body.size());
  report_progress(progress, "thin-structure removal: growing", 0.75);

  // Step 4: the fronts; feather-front voxels of the mask go.
  const double min_spacing = std::min({m.spacing.x, m.spacing.y, m.spacing.z});
  const int protect_steps = static_cast<int>(std::ceil((options.window_mm + min_spacing) / min_spacing));
  const std::vector<std::uint8_t> body_steps = body_shell_steps(m, kind, seeds.body, protect_steps);
  const std::vector<Front> front =
      grow_fronts(m, kind, thickness, body_steps, seeds, std::max(1, options.feather_sheet_cost));
  r.removed.geometry = m;
  r.removed.voxels.assign(mask.voxels.size(), 0);
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (mask.voxels[n] && front[n] == Front::feather) {
      r.removed.voxels[n] = 1;
      ++r.thin_voxels;
    }
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    mask.voxels[n] = (mask.voxels[n] != 0 && r.removed.voxels[n] == 0) ? 1 : 0;

  // Steps 5 and 6: loose sheet pieces, then the gaps beside the ones that stay.
  std::vector<std::uint8_t> loose_kept;
  if (options.second_pass) {
    report_progress(progress, "thin-structure removal: sheets left", 0.85);
    r.sheet_pass_voxels =
        remove_loose_sheets(mask, lt, thickness, options, r.removed, r.sheet_pieces, r.shell_layers_peeled, loose_kept);
    r.thin_voxels += r.sheet_pass_voxels;
  }
  if (options.fill_sheet_gaps && !loose_kept.empty())
    r.added_voxels = fill_sheet_gaps(hu, mask, lt, thickness, front, loose_kept, options);
  const std::int64_t left = before - r.thin_voxels;
  if (left == 0 || static_cast<double>(before - left) > options.max_removed_fraction * static_cast<double>(before))
    fail_too_much(options, before, left, voxel_mm3);

  // Step 7: islands.
  if (options.min_island_mm3 > 0) {
    report_progress(progress, "thin-structure removal: islands", 0.9);
    remove_islands(mask, options.min_island_mm3, r);
  }
  r.removed_voxels = r.thin_voxels + r.island_voxels;
  r.kept_voxels = before - r.removed_voxels + r.added_voxels;
  if (r.kept_voxels == 0 ||
      static_cast<double>(r.removed_voxels) > options.max_removed_fraction * static_cast<double>(before))
    fail_too_much(options, before, r.kept_voxels, voxel_mm3);
  r.removed_mm3 = static_cast<double>(r.removed_voxels) * voxel_mm3;
  r.kept_mm3 = static_cast<double>(r.kept_voxels) * voxel_mm3;
  report_progress(progress, "thin-structure removal", 1.0);
  return r;
}

}  // namespace ivorybill::volume
