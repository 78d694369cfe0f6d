// Removing feathers from a skin mask (thesis ch. 4: "feathers and skin have nearly the same density", so a
// threshold keeps the plumage; Wang edited it away by hand in Amira). Vanes are 0.3 mm sheets, the
// patagium (the skin fold that must stay) a 1.2 mm sheet, the rachis a rod of 1.4 → 0.5 mm diameter;
// at 1 mm voxels all of them are one voxel thick in the mask, so the decision uses the partial-volume
// thickness of volume/local_thickness.h:
//   1. a search mask: the skin mask plus every voxel above low_fill_fraction of the air–tissue contrast, so
//      single vanes (below the skin threshold at these voxel sizes) join up into the sheets they are;
//   2. feather seeds: search-mask voxels whose sheet thickness (min over directions) is below
//      min_thickness_mm, lie inside a thin sheet (at least seed_min_neighbours of their 26 neighbours are
//      thin too) and touch no solid sheet voxel (thickness in [min_thickness_mm, grow_max_thickness_mm),
//      cross thickness >= rod_max_thickness_mm): the rounded rim of the patagium is thin too, but it
//      borders the sheet it belongs to;
//      body seeds: mask voxels deeper than the window (not near the boundary);
//   3. candidates (what feathers may take): voxels thinner than grow_max_thickness_mm (stacked vanes,
//      rachis with its vanes) or rod-like (cross thickness below rod_max_thickness_mm: the rachis root, as
//      thick as the patagium but a rod);
//   4. both fronts grow at once, breadth-first over 26-neighbours (the body through the whole search mask,
//      feathers through candidates only); each voxel goes to the front that reaches it first, ties to the
//      body. The patagium, attached to the arm along two edges, is reached from the body first except near
//      where a feather touches it; a feather, attached by its root only, goes to the feather front; the
//      body surface is never candidate (a window thick along its normal), so it is never peeled;
//   5. feather-front voxels of the skin mask are removed. The fronts leave vanes stacked on a folded wing
//      (the tucked pose's shingled remiges read 1.5–2.4 mm, as thick as the patagium, and the body front
//      reaches them first), so a second pass looks at sheet pieces: the connected parts of what is left that
//      are thinner than sheet_max_thickness_mm, cut from the thicker body. A piece with max_attached_fraction
//      or more of its voxels touching the body is the body's own surface layer and stays. Of the others
//      (sheets reaching out of the body) a piece goes when it is a stack of vanes (median thickness at least
//      stack_min_thickness_mm: the patagium, one 1.2 mm sheet, reads 1.21–1.35 mm) or hangs by a root
//      (attached over less than min_attachment_mm2, the contact voxels' face area: a feather is attached by
//      one end, the patagium along two arm edges, ~190 mm² per wing at the sample preset). On fine grids the
//      thick body's own surface voxels read thinner than sheet_max along lines tangent to it and would join
//      every sheet rooted in the arm into one piece (at the thesis preset, 0.26 mm voxels, the patagium and the
//      stacked remiges beside it: 11% of the feathers stayed); the whole voxel layers of that surface are
//      left out of the pieces (peel_body_shell: none at 1.04 or 0.52 mm, one at 0.26 mm) and given back to
//      the nearest piece afterwards;
//   6. the patagium voxels the threshold missed are added back (fill_sheet_gaps): search voxels the body
//      front took, beside a loose piece that stays, sheet-thin, above gap_min_fill_fraction and the HU
//      maximum along their sheet normal (sample tucked: patagium kept 93.2% -> 99.2%, 248 voxels added);
//   7. remaining pieces below min_island_mm3 (feather fragments cut off) go too.
// Units: mm, mm³, HU.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::volume {

struct ThinStructureOptions {
  double min_thickness_mm = 0.8;       // sheets thinner than this go (vanes 0.3 mm; patagium 1.2 mm stays)
  double grow_max_thickness_mm = 1.6;  // sheets up to this thick, joined to seeds, go (stacked vanes, rachis + vane)
  double rod_max_thickness_mm = 1.7;   // rods up to this diameter, joined to seeds, go (rachis root 1.4 mm)
  double low_fill_fraction = 0.15;     // search mask level, fraction of the air–tissue contrast (0: skin mask only)
  int feather_sheet_cost = 1;          // steps the feather front pays per solid-sheet voxel (1: no slowing)
  bool inherit_neighbour_thickness = true;  // a voxel reads the thickest of its 26 neighbours (sheet halos)
  bool exclude_rim_seeds = false;           // thin voxels touching a solid sheet seed nothing
  int seed_min_neighbours = 2;           // a feather seed has this many seed neighbours of 26 (a sheet, not a rim line)
  bool second_pass = true;               // step 5: loose sheet pieces left by the fronts go
  double sheet_max_thickness_mm = 2.6;   // step 5: mask voxels thinner than this form sheet pieces
  bool peel_body_shell = true;           // step 5: ... less the thick body's surface layer, which reads thin too
  double stack_min_thickness_mm = 1.45;  // step 5: a loose piece this thick (median) is stacked vanes (0: off)
  double min_attachment_mm2 = 80;        // step 5: a loose piece attached over less than this hangs by a root (0: off)
  double max_attached_fraction = 0.5;    // step 5: pieces with this share of voxels touching the body are its surface
  bool fill_sheet_gaps = true;           // step 6: sheet voxels the threshold missed beside loose pieces join the mask
  double gap_min_fill_fraction = 0.3;    // step 6: ... when above this fraction of the air–tissue contrast
  double min_island_mm3 = 50;            // remaining pieces smaller than this go, mm³ (0: keep all)
  double window_mm = 3.0;                // local-thickness window half-length, mm (volume/local_thickness.h)
  double air_hu = -1000;                 // fill fraction 0, HU (the histogram's air peak)
  double tissue_hu = 60;                 // fill fraction 1, HU (the soft-tissue peak)
  double max_removed_fraction = 0.5;     // removing more of the mask than this is an error (limit larger than the body)
  // "" when valid, else what is wrong. With a grid, min_thickness_mm must also reach the resolvable limit
  // of that grid (resolvable_thickness_mm).
  std::string validate(const ImageGeometry* grid = nullptr) const;
};

// The thinnest sheet the partial-volume thickness separates from noise on this grid: 5% of the smallest
// voxel spacing (such a sheet moves one voxel by 5% of the air–tissue contrast, ~53 HU at the phantom's
// levels, 2.6 σ of its 20 HU noise; thinner limits only select noise).
double resolvable_thickness_mm(const ImageGeometry& grid);

struct ThinStructureResult {
  LabelMap removed;                 // on the mask's grid: 1 where a voxel was removed
  std::int64_t removed_voxels = 0;  // total (thin pieces + islands)
  double removed_mm3 = 0;
  std::int64_t thin_voxels = 0;        // removed as thin pieces
  std::int64_t body_seed_voxels = 0;   // deep body voxels (body front start)
  std::int64_t sheet_pass_voxels = 0;  // removed by the second pass (included in thin_voxels)
  int sheet_pieces = 0;                // loose sheet pieces the second pass removed
  int shell_layers_peeled = 0;         // voxel layers of the body's surface left out of the sheet pieces (step 5)
  std::int64_t added_voxels = 0;       // sheet gaps filled (step 6: not in the input mask, not in `removed`)
  std::int64_t island_voxels = 0;      // removed as small islands afterwards
  int islands = 0;
  std::int64_t seed_voxels = 0;      // voxels below min_thickness_mm
  std::int64_t boundary_voxels = 0;  // voxels whose thickness was measured
  std::int64_t kept_voxels = 0;
  double kept_mm3 = 0;
  nlohmann::json to_json() const;  // counts and volumes (not the mask)
};

// Removes thin structures from `mask` (in place; 0/1 values) using the HU of `hu` (mask may be a crop of
// hu's grid). Throws ConfigError for invalid options (naming the field, value and limit) and
// InvalidInputError when more than max_removed_fraction of the mask would go (the limit is thicker than
// the body) or nothing would be left.
ThinStructureResult remove_thin_structures(const Volume& hu, LabelMap& mask, const ThinStructureOptions& options,
                                           const ProgressCallback& progress = {});

}  // namespace ivorybill::volume
