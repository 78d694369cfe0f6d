// Manual overrides of a mask, like Amira's grouped segmentation edits (thesis ch. 4: the feathers were
// edited away by hand): a small YAML file lists regions to `erase` (set to 0), `add` (set to 1) or `keep`
// (restore what a reference mask — e.g. the skin mask before feather removal — had there). A region is a
// box (mm LPS or voxel index) or a polygon over a range of axial slices. Format: docs/mask_edits.md.
// Edits apply in file order, so a later edit wins where regions overlap.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"

namespace ivorybill::volume {

enum class MaskEditAction { erase, add, keep };
enum class MaskEditFrame { lps_mm, voxel };  // mm LPS, or voxel index (i, j, k) of the volume's grid

struct MaskEdit {
  MaskEditAction action = MaskEditAction::erase;
  MaskEditFrame frame = MaskEditFrame::lps_mm;
  bool is_box = true;
  glm::dvec3 box_min{0.0}, box_max{0.0};  // box corners (inclusive), in the frame
  std::vector<glm::dvec2> polygon;        // (x, y) mm or (i, j) voxel; >= 3 points
  double slice_lo = 0, slice_hi = 0;      // polygon: z range in mm (lps_mm) or k range (voxel), inclusive
  std::string label;                      // optional name, for reports
  int line = 0;                           // line of the edit in the file (1-based), for messages
};

struct MaskEdits {
  std::string source;  // file name (messages)
  std::vector<MaskEdit> edits;
};

// Parses the YAML text; `source` names it in messages. Throws ConfigError naming source:line, the field,
// the value and what is allowed (unknown keys are errors).
MaskEdits parse_mask_edits(const std::string& text, const std::string& source);
// Reads and parses a file; IOError when it cannot be read.
MaskEdits read_mask_edits(const std::filesystem::path& path);

struct MaskEditReport {
  struct Item {
    std::string action, label;
    int line = 0;
    std::int64_t region_voxels = 0;  // voxels of the mask's grid inside the region
    std::int64_t changed_voxels = 0;
  };
  std::vector<Item> items;
  std::int64_t changed_voxels = 0;
  nlohmann::json to_json() const;
};

// Applies the edits to `mask` (on `volume_grid` or a crop of it; voxel-frame regions index volume_grid).
// `reference` (same grid as mask) is needed by `keep`. Throws InvalidInputError naming source:line, the
// field, the value and the volume's limit when a region lies outside the volume (e.g. slices beyond the
// last), ConfigError when `keep` has no reference.
MaskEditReport apply_mask_edits(LabelMap& mask, const MaskEdits& edits, const ImageGeometry& volume_grid,
                                const LabelMap* reference = nullptr);

}  // namespace ivorybill::volume
