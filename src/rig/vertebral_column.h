// The vertebral column as the scan often leaves it: one piece from the skull's base to the tail, because the
// joints between vertebrae are thinner than the voxel (sample phantom: 1.04 x 1.04 x 1.67 mm voxels, the neck
// running mostly along the 1.67 mm axis, no gap between vertebrae in the mask). Its parts are told apart by
// their cross-section instead of by gaps.
//
// Levels: geodesic distance inside the piece (Dijkstra over 26-neighbour steps, mm) from its most anterior
// voxel, cut into slabs of `step_mm`. Along a tube each slab is a cross-section, so the slabs' centroids trace
// the column's centreline and their lateral extent is its width, however the neck curves.
//
// Partition: the neck is narrower than the thorax (sample phantom: 4.2 vs 6.2 mm; in a real bird the
// thoracic vertebrae carry the ribs), and the synsacrum, fused with the pelvis, is far wider (21 mm). The
// log width profile is fitted by three constant segments (least squares, both ends' caps trimmed); a
// boundary is kept when the widths on its two sides differ by at least `min_width_ratio`, and moved back to
// the first level of the widening (past the narrow side's median + 15 %).
// Units: mm, LPS.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"

namespace ivorybill::rig {

struct ColumnLevels {
  double step_mm = 0.0;
  std::vector<glm::dvec3> centre;        // per level: centroid of its voxels, mm LPS
  std::vector<double> arc_mm;            // per level: geodesic distance of its middle from the anterior tip
  std::vector<double> width_mm;          // per level: extent along the lateral axis, plus one spacing along it
  std::vector<std::int64_t> voxels;      // per level: voxel count (0: no voxel at that distance)
  std::vector<std::size_t> voxel_index;  // the piece's voxels (linear index into the label map)
  std::vector<int> level_of;             // per voxel_index entry: its level
};

// Levels of the voxels labelled `label`, from the one farthest along `anterior`, widths along `lateral`.
// step_mm <= 0: the geometric-mean spacing. InvalidInputError when no voxel has the label. Only the
// 26-connected part reached from the tip gets levels; the rest keeps level -1.
ColumnLevels column_levels(const LabelMap& labels, std::uint8_t label, const glm::dvec3& anterior,
                           const glm::dvec3& lateral, double step_mm = 0.0);

struct ColumnPartitionOptions {
  bool find_neck = true;       // look for a narrower anterior part
  bool find_synsacrum = true;  // look for a wider posterior part
  double min_width_ratio = 1.25;
  // A part shorter than this many levels is no part (noise in the profile of a uniform rod).
  int min_levels = 4;
};

struct ColumnPartition {
  ColumnLevels levels;
  int neck_end = -1;         // levels [0, neck_end) are the neck; -1: none found
  int synsacrum_begin = -1;  // levels [synsacrum_begin, end) are the synsacrum; -1: none found
  double neck_width_mm = 0.0, thorax_width_mm = 0.0, synsacrum_width_mm = 0.0;  // segment medians
  std::string evidence;  // the widths and where the boundaries fell, for bones.json
};

ColumnPartition partition_column(ColumnLevels levels, const ColumnPartitionOptions& options = {});

}  // namespace ivorybill::rig
