#include "rig/bone_separation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "core/error.h"
#include "rig/bend_split.h"
#include "rig/bone_naming.h"
#include "rig/vertebral_column.h"
#include "volume/connected_components.h"
#include "volume/distance_transform.h"
#include "volume/grid_dijkstra.h"
#include "volume/inscribed_ball_radius.h"
#include "volume/union_find.h"
#include "volume/voxel_neighbours.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr float kInfF = std::numeric_limits<float>::infinity();

std::string fmt_point(const dvec3& p) { return fmt::format("({:.1f}, {:.1f}, {:.1f}) mm LPS", p.x, p.y, p.z); }

// The 26 neighbours of a voxel and the lengths of the steps to them, mm.
struct Steps {
  volume::VoxelNeighbours nb;
  std::array<float, 26> mm{};
  explicit Steps(const ImageGeometry& g) : nb(g, volume::Connectivity::full26) {
    for (std::size_t n = 0; n < nb.size(); ++n) mm[n] = static_cast<float>(nb.length_mm(n, g.spacing));
  }
};

struct Grid {
  const ImageGeometry& g;
  std::int64_t ni, nj, nk;
  explicit Grid(const ImageGeometry& geo) : g(geo), ni(geo.dims[0]), nj(geo.dims[1]), nk(geo.dims[2]) {}
  std::array<std::int64_t, 3> ijk(std::size_t v) const {
    const auto s = static_cast<std::int64_t>(v);
    return {s % ni, (s / ni) % nj, s / (ni * nj)};
  }
  dvec3 point(std::size_t v) const {
    const auto c = ijk(v);
    return g.index_to_physical(dvec3(c[0], c[1], c[2]));
  }
};

// Each bone's voxel count, volume, centroid, bounding box, main axis and length from r.labels, over the
// mask's voxels `order` (r.bones sized to the labels; bones[i].label == i + 1).
void gather_bone_statistics(const Grid& grid, const std::vector<std::size_t>& order, BoneSeparationResult& r) {
  const ImageGeometry& g = grid.g;
  const double voxel_mm3 = g.voxel_volume_mm3();
  const double min_spacing = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  for (std::size_t i = 0; i < r.bones.size(); ++i) {
    auto& b = r.bones[i];
    b.label = static_cast<std::uint8_t>(i + 1);
    b.voxel_count = 0;
    b.centroid = dvec3(0.0);
    b.bbox_min = {g.dims[0], g.dims[1], g.dims[2]};
    b.bbox_max = {-1, -1, -1};
  }
  for (std::size_t v : order) {
    auto& b = r.bones[static_cast<std::size_t>(r.labels.voxels[v] - 1)];
    ++b.voxel_count;
    b.centroid += grid.point(v);
    const auto at = grid.ijk(v);
    for (int a = 0; a < 3; ++a) {
      b.bbox_min[a] = std::min(b.bbox_min[a], at[a]);
      b.bbox_max[a] = std::max(b.bbox_max[a], at[a]);
    }
  }
  for (auto& b : r.bones) {
    b.volume_mm3 = static_cast<double>(b.voxel_count) * voxel_mm3;
    b.centroid /= static_cast<double>(b.voxel_count);
  }
  std::vector<Eigen::Matrix3d> second(r.bones.size(), Eigen::Matrix3d::Zero());
  for (std::size_t v : order) {
    const int lab = r.labels.voxels[v];
    const dvec3 q = grid.point(v) - r.bones[static_cast<std::size_t>(lab - 1)].centroid;
    const Eigen::Vector3d e(q.x, q.y, q.z);
    second[static_cast<std::size_t>(lab - 1)] += e * e.transpose();
  }
  for (std::size_t i = 0; i < r.bones.size(); ++i) {
    auto& b = r.bones[i];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(second[i] / static_cast<double>(b.voxel_count));
    const Eigen::Vector3d ax = eig.eigenvectors().col(2);
    b.main_axis = glm::normalize(dvec3(ax.x(), ax.y(), ax.z()));
    // Extent of a uniform rod from its variance (length^2 / 12), never less than a voxel.
    b.length_mm = std::max(min_spacing, std::sqrt(12.0 * std::max(0.0, eig.eigenvalues()(2))));
    b.breadth_mm = std::max(min_spacing, std::sqrt(12.0 * std::max(0.0, eig.eigenvalues()(1))));
  }
}

// 7. A vertebral column left in one piece (no gaps between the vertebrae at the scan's resolution): the neck
// and the synsacrum the naming could not find are cut from the thoracic spine by its width profile
// (vertebral_column.h). The neck becomes one bone, "neck" (its vertebrae stay unseparated); the
// synsacrum takes its name. Missing entries say what happened.
void split_merged_column(const Grid& grid, const std::vector<std::size_t>& order, int cervical_count,
                         BoneSeparationResult& r) {
  const SeparatedBone* spine = r.find("thoracic_spine");
  if (!spine || spine->from_seed) return;
  const bool want_neck = !r.find("cervical_1") && !r.find("neck");
  const bool want_synsacrum = !r.find("synsacrum");
  if (!want_neck && !want_synsacrum) return;
  if (r.bones.size() + 2 > 255) {
    r.warnings.push_back("the vertebral column is not partitioned: the label map holds 254 bones or more already");
    return;
  }
  const std::uint8_t spine_label = spine->label;
  ColumnPartitionOptions po;
  po.find_neck = want_neck;
  po.find_synsacrum = want_synsacrum;
  const ColumnPartition part = partition_column(column_levels(r.labels, spine_label, r.axes.anterior, r.axes.left), po);
  const auto note = [&](const std::string& prefix, const std::string& text) {
    for (auto& m : r.missing)
      if (m.rfind(prefix, 0) == 0) m += "; " + text;
  };
  if (part.neck_end < 0 && part.synsacrum_begin < 0) {
    if (want_neck) note("cervical_1:", "the column shows no narrower neck either: " + part.evidence);
    if (want_synsacrum) note("synsacrum:", "the column shows no wider synsacrum either: " + part.evidence);
    return;
  }
  const auto add = [&](const std::string& name, const std::string& reason) {
    SeparatedBone b;
    b.name = name;
    b.reason = reason;
    r.bones.push_back(b);
    return static_cast<std::uint8_t>(r.bones.size());
  };
  const std::uint8_t neck = part.neck_end >= 0 ? add("neck",
                                                     "anterior, narrower part of the vertebral column "
                                                     "(its vertebrae not separable): " +
                                                         part.evidence)
                                               : 0;
  const std::uint8_t syn = part.synsacrum_begin >= 0 ? add("synsacrum",
                                                           "posterior, wider part of the vertebral "
                                                           "column: " +
                                                               part.evidence)
                                                     : 0;
  const ColumnLevels& lv = part.levels;
  for (std::size_t i = 0; i < lv.voxel_index.size(); ++i) {
    const int l = lv.level_of[i];
    if (l < 0) continue;
    if (neck && l < part.neck_end) r.labels.voxels[lv.voxel_index[i]] = neck;
    if (syn && l >= part.synsacrum_begin) r.labels.voxels[lv.voxel_index[i]] = syn;
  }
  const BodyAxes axes = r.axes;
  gather_bone_statistics(grid, order, r);
  for (auto& b : r.bones) b.body = axes.to_body(b.centroid);
  r.bones[spine_label - 1u].reason += "; neck and synsacrum cut off by the width profile where found";
  if (neck) {
    note("cervical_1:",
         fmt::format("the neck is labelled as one bone, 'neck' ({} vertebrae not separable)", cervical_count));
    for (int k = 2; k <= cervical_count; ++k) note(fmt::format("cervical_{}:", k), "see cervical_1");
  }
  if (syn)
    r.missing.erase(std::remove_if(r.missing.begin(), r.missing.end(),
                                   [](const std::string& m) { return m.rfind("synsacrum:", 0) == 0; }),
                    r.missing.end());
}

}  // namespace

std::string BoneSeparationOptions::validate() const {
  auto bad = [](double v, double lo, double hi) { return !std::isfinite(v) || v < lo || v > hi; };
  if (bad(min_piece_mm3, 0, 1e6)) return fmt::format("min_piece_mm3 = {} is outside [0, 1e6] mm3", min_piece_mm3);
  if (bad(constriction_ratio, 0, 1))
    return fmt::format("constriction_ratio = {} is outside [0, 1]", constriction_ratio);
  if (bad(min_split_depth_voxels, 0, 100))
    return fmt::format("min_split_depth_voxels = {} is outside [0, 100]", min_split_depth_voxels);
  if (bad(max_hole_mm3, 0, 1e9)) return fmt::format("max_hole_mm3 = {} is outside [0, 1e9] mm3", max_hole_mm3);
  if (bad(thickness_jump_ratio, 0, 1))
    return fmt::format("thickness_jump_ratio = {} is outside [0, 1]", thickness_jump_ratio);
  if (bad(min_jump_voxels, 0, 100)) return fmt::format("min_jump_voxels = {} is outside [0, 100]", min_jump_voxels);
  if (bad(min_jump_piece_voxels, 0, 1e9))
    return fmt::format("min_jump_piece_voxels = {} is outside [0, 1e9]", min_jump_piece_voxels);
  if (bad(min_split_piece_mm3, 0, 1e6))
    return fmt::format("min_split_piece_mm3 = {} is outside [0, 1e6] mm3", min_split_piece_mm3);
  if (bad(bend_turn_deg, 0, 180)) return fmt::format("bend_turn_deg = {} is outside [0, 180] deg", bend_turn_deg);
  if (bad(midline_fraction, 0, 0.5)) return fmt::format("midline_fraction = {} is outside [0, 0.5]", midline_fraction);
  if (bad(max_joint_gap_mm, 0, 1000))
    return fmt::format("max_joint_gap_mm = {} is outside [0, 1000] mm", max_joint_gap_mm);
  if (cervical_count < 1 || cervical_count > 30)
    return fmt::format("cervical_count = {} is outside [1, 30]", cervical_count);
  if (bad(max_seed_distance_mm, 0, 1000))
    return fmt::format("max_seed_distance_mm = {} is outside [0, 1000] mm", max_seed_distance_mm);
  return "";
}

nlohmann::json BodyAxes::to_json() const {
  auto v = [](const dvec3& x) { return nlohmann::json::array({x.x, x.y, x.z}); };
  return {{"origin_mm", v(origin)}, {"anterior", v(anterior)},          {"left", v(left)},
          {"dorsal", v(dorsal)},    {"body_length_mm", body_length_mm}, {"plane_given", plane_given},
          {"evidence", evidence}};
}

nlohmann::json SeparatedBone::to_json() const {
  auto v = [](const dvec3& x) { return nlohmann::json::array({x.x, x.y, x.z}); };
  return {{"label", label},
          {"name", name},
          {"reason", reason},
          {"from_seed", from_seed},
          {"cut_at_bend", cut_at_bend},
          {"voxels", voxel_count},
          {"volume_mm3", volume_mm3},
          {"centroid_mm", v(centroid)},
          {"body_mm", v(body)},
          {"axis", v(main_axis)},
          {"length_mm", length_mm},
          {"breadth_mm", breadth_mm}};
}

const SeparatedBone* BoneSeparationResult::find(const std::string& name) const {
  for (const auto& b : bones)
    if (b.name == name) return &b;
  return nullptr;
}

int BoneSeparationResult::named_count() const {
  int n = 0;
  for (const auto& b : bones) n += !b.name.empty();
  return n;
}

nlohmann::json BoneSeparationResult::to_json() const {
  nlohmann::json j = {{"connected_pieces", connected_pieces},
                      {"split_pieces", split_pieces},
                      {"named", named_count()},
                      {"dropped_mm3", dropped_mm3},
                      {"filled_holes_mm3", filled_holes_mm3},
                      {"seconds", seconds},
                      {"axes", axes.to_json()},
                      {"missing", missing},
                      {"warnings", warnings}};
  j["bones"] = nlohmann::json::array();
  for (const auto& b : bones) j["bones"].push_back(b.to_json());
  return j;
}

std::vector<std::string> expected_bone_names(int cervical_count) {
  std::vector<std::string> n = {"skull", "pygostyle", "sternum", "furcula", "thoracic_spine", "synsacrum"};
  for (int k = 1; k <= cervical_count; ++k) n.push_back(fmt::format("cervical_{}", k));
  for (const char* s : {"l_", "r_"})
    for (const char* b :
         {"coracoid", "scapula", "humerus", "radius", "ulna", "carpometacarpus", "major_digit", "alular_digit", "femur",
          "tibiotarsus", "tarsometatarsus", "toe_1", "toe_2", "toe_3", "toe_4"})
      n.push_back(std::string(s) + b);
  return n;
}

namespace {

// 1. The 26-connected pieces of the mask and the voxels of the pieces kept (at least min_piece_mm3).
struct ConnectedPieces {
  std::vector<std::int32_t> piece;  // per voxel: its connected piece, in scan order of first voxels; −1: none
  std::vector<std::int64_t> size;   // voxels per piece
  LabelMap kept;                    // 0/1: the kept pieces' voxels (with their small holes once filled)
};

ConnectedPieces connected_pieces(const LabelMap& mask, double min_piece_mm3, BoneSeparationResult& r) {
  const double voxel_mm3 = mask.geometry.voxel_volume_mm3();
  const volume::RunLabelling runs = volume::label_runs(mask, true, volume::Connectivity::full26);
  if (runs.component_count == 0) throw InvalidInputError("bone separation: the bone mask is empty (no nonzero voxel)");
  ConnectedPieces p;
  p.piece = volume::voxel_components(runs);
  p.size = volume::component_voxel_counts(runs);
  std::vector<std::uint8_t> keep(p.size.size(), 0);
  for (std::size_t c = 0; c < p.size.size(); ++c) {
    const double mm3 = static_cast<double>(p.size[c]) * voxel_mm3;
    keep[c] = mm3 >= min_piece_mm3;
    if (keep[c])
      ++r.connected_pieces;
    else
      r.dropped_mm3 += mm3;
  }
  if (r.connected_pieces == 0)
    throw InvalidInputError(
        fmt::format("bone separation: every piece of the bone mask is below min_piece_mm3 = {} mm3", min_piece_mm3));
  p.kept.geometry = mask.geometry;
  p.kept.voxels.assign(mask.voxels.size(), 0);
  for (std::size_t v = 0; v < mask.voxels.size(); ++v) p.kept.voxels[v] = p.piece[v] >= 0 && keep[p.piece[v]];
  return p;
}

// Holes: background enclosed by bone (6-connected, not reaching the volume's border) is the marrow or air
// inside a cortex whose wall the threshold kept; up to max_hole_mm3 it is bone, of the piece around it (the
// one with the most faces against the hole, the first in scan order on a tie). Returns the volume filled.
double fill_small_holes(ConnectedPieces& p, double max_hole_mm3) {
  const ImageGeometry& g = p.kept.geometry;
  const double voxel_mm3 = g.voxel_volume_mm3();
  const volume::RunLabelling background = volume::label_runs(p.kept, false, volume::Connectivity::faces6);
  const std::vector<std::uint8_t> open = volume::border_components(background);
  const std::vector<std::int64_t> size = volume::component_voxel_counts(background);
  std::vector<std::uint8_t> small(size.size(), 0);
  for (std::size_t c = 0; c < size.size(); ++c)
    small[c] = !open[c] && static_cast<double>(size[c]) * voxel_mm3 <= max_hole_mm3;
  const std::vector<std::vector<std::size_t>> holes = volume::component_voxels(background, small);
  const volume::VoxelNeighbours faces(g, volume::Connectivity::faces6);
  double filled_mm3 = 0.0;
  std::map<std::int32_t, std::int64_t> contact;  // piece -> faces against the hole
  for (const std::vector<std::size_t>& hole : holes) {
    if (hole.empty()) continue;
    contact.clear();
    // Two holes are never face neighbours, so a hole's neighbours are bone of the kept pieces only.
    for (const std::size_t v : hole)
      faces.for_each(v, [&](std::size_t w, std::size_t) {
        if (p.kept.voxels[w]) ++contact[p.piece[w]];
      });
    if (contact.empty()) continue;
    std::int32_t around = -1;
    std::int64_t most = 0;
    for (const auto& [piece, faces_against] : contact)
      if (faces_against > most) around = piece, most = faces_against;
    for (const std::size_t v : hole) p.kept.voxels[v] = 1, p.piece[v] = around;
    filled_mm3 += static_cast<double>(hole.size()) * voxel_mm3;
  }
  return filled_mm3;
}

// Neighbours across a jump of thickness (inscribed-ball radius) lie in different bones: the thinner radius
// below `ratio` times the thicker and at least `min_mm` below it.
struct ThicknessJump {
  const std::vector<float>& radius;
  double ratio = 0.0, min_mm = 0.0;
  bool operator()(std::size_t a, std::size_t b) const {
    if (ratio <= 0.0) return false;
    const float lo = std::min(radius[a], radius[b]), hi = std::max(radius[a], radius[b]);
    return lo < ratio * hi && hi - lo >= min_mm;
  }
};

// 2a. Landmarks: the nearest kept voxel of each, within max_seed_distance_mm; a landmark farther away marks a
// missing bone (`missing`) or, with strict_seeds, is an error.
struct PlacedSeeds {
  std::vector<BoneSeed> seeds;        // the landmarks placed
  std::vector<std::size_t> voxel;     // per placed landmark: its voxel
  std::vector<std::string> unplaced;  // names of the landmarks too far from the mask
};

PlacedSeeds place_seeds(const std::vector<BoneSeed>& seeds, const LabelMap& kept, const BoneSeparationOptions& o,
                        std::vector<std::string>& missing) {
  const ImageGeometry& g = kept.geometry;
  PlacedSeeds out;
  std::set<std::string> names;
  for (const auto& s : seeds) {
    if (s.name.empty())
      throw InvalidInputError(fmt::format("bone separation: the landmark at {} has no name", fmt_point(s.position)));
    if (!names.insert(s.name).second)
      throw InvalidInputError(
          fmt::format("bone separation: landmark '{}' is given twice (one landmark per bone)", s.name));
    const dvec3 c = g.physical_to_index(s.position);
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_v = 0;
    std::array<std::int64_t, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      const double reach = o.max_seed_distance_mm / g.spacing[a] + 1;
      lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(c[a] - reach)));
      hi[a] = std::min<std::int64_t>(g.dims[a] - 1, static_cast<std::int64_t>(std::ceil(c[a] + reach)));
    }
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
          const std::size_t v = g.linear_index(i, j, k);
          if (!kept.voxels[v]) continue;
          const double dd = glm::length(g.index_to_physical(dvec3(i, j, k)) - s.position);
          if (dd < best) best = dd, best_v = v;
        }
    if (best > o.max_seed_distance_mm) {
      const std::string why = fmt::format(
          "its landmark at {} is {} from the bone mask (limit max_seed_distance_mm = {} mm): the bone is missing "
          "from "
          "the mask (too thin or faint for the bone threshold?) or the landmark belongs to another scan or pose",
          fmt_point(s.position),
          std::isfinite(best) ? fmt::format("{:.1f} mm", best) : std::string("farther than the limit"),
          o.max_seed_distance_mm);
      if (o.strict_seeds) throw InvalidInputError(fmt::format("bone separation: landmark '{}': {}", s.name, why));
      missing.push_back(s.name + ": " + why);
      out.unplaced.push_back(s.name);
      continue;
    }
    out.seeds.push_back(s);
    out.voxel.push_back(best_v);
  }
  return out;
}

// The pieces of step 2 while they are being split: per kept voxel its piece (−1: none yet), and per piece
// the landmark it holds (−1: none) and whether a thickness jump alone split it off.
struct PieceSplit {
  std::vector<int> piece;
  int count = 0;
  std::vector<int> seed;
  std::vector<char> from_jump;
  std::vector<char> at_bend;  // per piece: a part of a bend cut (empty: no bend was searched)
  int first_unseeded = 0;     // pieces below this hold landmarks
};

// Seeded flood: a geodesic Voronoi partition of the kept voxels reachable from `sources` (Dijkstra from all
// of them at once), each step costing its length divided by the local half-width (the distance transform,
// at least floor_mm), so that fronts crawl through a narrow joint and the partition boundary settles there;
// between touching bones of equal width (the phantom's vertebrae) it lies midway between the seeds. `part`
// holds the sources' piece numbers on entry; voxels not reachable from a source keep theirs (−1).
void geodesic_flood(const LabelMap& kept, const std::vector<float>& dt, const Steps& st, double floor_mm,
                    std::vector<int>& part, const std::vector<std::size_t>& sources) {
  std::vector<double> cost(kept.voxels.size(), std::numeric_limits<double>::infinity());
  for (std::size_t v : sources) cost[v] = 0;
  volume::grid_dijkstra(st.nb, cost, sources, [&](std::size_t v, double cv, std::size_t w, std::size_t n) {
    if (!kept.voxels[w]) return false;
    const double cw = cv + st.mm[n] / std::max<double>(dt[w], floor_mm);
    if (cw >= cost[w]) return false;
    cost[w] = cw;
    part[w] = part[v];
    return true;
  });
}

// The landmarks' voxels start one piece each (two landmarks on one voxel are an error).
void start_seed_pieces(const PlacedSeeds& placed, PieceSplit& s) {
  for (std::size_t i = 0; i < placed.voxel.size(); ++i) {
    const std::size_t v = placed.voxel[i];
    if (s.piece[v] >= 0) {
      const std::string other =
          placed.seeds[static_cast<std::size_t>(s.seed[static_cast<std::size_t>(s.piece[v])])].name;
      throw InvalidInputError(
          fmt::format("bone separation: landmarks '{}' and '{}' fall on the same voxel", other, placed.seeds[i].name));
    }
    s.piece[v] = s.count++;
    s.seed.push_back(static_cast<int>(i));
  }
  s.first_unseeded = s.count;
}

// The merge-tree watershed of the distance transform over the voxels no landmark flood reached.
struct MergeTree {
  volume::UnionFind uf;
  std::vector<int> basin;       // per voxel: its basin (a union-find index), −1: none
  std::vector<float> peak;      // per basin root: the highest distance in it
  std::vector<float> sep;       // per basin: the highest saddle at which it was kept apart from a neighbour
  std::vector<char> jump_born;  // per basin: started beside another basin across a jump of thickness
};

// Floods from the distance maxima downward (voxels in `order`); two basins that meet stay apart when the
// saddle is below constriction_ratio times the thinner one's peak and at least `depth` mm below it.
MergeTree merge_tree(const std::vector<std::size_t>& order, const std::vector<int>& piece, const std::vector<float>& dt,
                     const Steps& st, const ThicknessJump& jump, double constriction_ratio, double depth) {
  MergeTree t;
  t.basin.assign(piece.size(), -1);
  std::vector<std::uint32_t> roots;
  for (std::size_t v : order) {
    if (piece[v] >= 0) continue;  // seeded
    roots.clear();
    bool cut = false;  // a neighbour in a basin lies across a jump of thickness
    st.nb.for_each(v, [&](std::size_t w, std::size_t) {
      if (t.basin[w] < 0) return;
      if (jump(v, w))
        cut = true;
      else
        roots.push_back(t.uf.find(static_cast<std::uint32_t>(t.basin[w])));
    });
    std::sort(roots.begin(), roots.end());
    roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
    if (roots.empty()) {
      t.basin[v] = static_cast<int>(t.uf.add());
      t.peak.push_back(dt[v]);
      t.sep.push_back(0.0f);
      t.jump_born.push_back(cut ? 1 : 0);
      continue;
    }
    std::sort(roots.begin(), roots.end(), [&](std::uint32_t x, std::uint32_t y) { return t.peak[x] > t.peak[y]; });
    std::uint32_t keep = roots[0];
    const double saddle = dt[v];
    for (std::size_t q = 1; q < roots.size(); ++q) {
      const std::uint32_t other = t.uf.find(roots[q]);
      const std::uint32_t main = t.uf.find(keep);
      if (other == main) continue;
      const double thinner = std::min(t.peak[main], t.peak[other]);
      const bool joint = saddle < constriction_ratio * thinner && thinner - saddle >= depth;
      if (!joint) {
        t.uf.link(other, main);
        t.peak[main] = std::max(t.peak[main], t.peak[other]);
        t.sep[main] = std::max(t.sep[main], t.sep[other]);
        t.jump_born[main] |= t.jump_born[other];
      } else {
        t.sep[main] = std::max<float>(t.sep[main], static_cast<float>(saddle));
        t.sep[other] = std::max<float>(t.sep[other], static_cast<float>(saddle));
      }
      keep = t.uf.find(main);
    }
    t.basin[v] = static_cast<int>(keep);
  }
  return t;
}

// Basins -> pieces. Each basin's core (the voxels above the saddle it was separated at, i.e. not in the neck)
// seeds the same flood as the landmarks: the merge tree decides how many bones there are, the flood where
// the boundary between them runs (the tree alone hands a whole neck to whichever side reached it first).
void pieces_from_basins(const std::vector<std::size_t>& order, MergeTree& t, const LabelMap& kept,
                        const std::vector<float>& dt, const Steps& st, double floor_mm, PieceSplit& s) {
  std::map<std::uint32_t, int> basin_piece;
  s.from_jump.assign(static_cast<std::size_t>(s.count), 0);
  std::vector<std::size_t> cores;
  std::vector<int> part(kept.voxels.size(), -1);
  for (std::size_t v : order) {
    if (t.basin[v] < 0) continue;
    const std::uint32_t root = t.uf.find(static_cast<std::uint32_t>(t.basin[v]));
    auto it = basin_piece.find(root);
    if (it == basin_piece.end()) {
      it = basin_piece.emplace(root, s.count++).first;
      s.seed.push_back(-1);
      s.from_jump.push_back(t.jump_born[root]);
    }
    if (dt[v] > t.sep[root] || t.sep[root] == 0.0f) {
      part[v] = it->second;
      cores.push_back(v);
    }
  }
  geodesic_flood(kept, dt, st, floor_mm, part, cores);
  for (std::size_t v : order)
    if (t.basin[v] >= 0) s.piece[v] = part[v];
}

// Split-off parts smaller than min_split_piece_mm3 (a part split off by a thickness jump alone: also smaller
// than min_jump_piece_voxels) go back to the neighbouring piece they touch most; up to 8 rounds.
void merge_small_parts(const std::vector<std::size_t>& order, const Steps& st, const BoneSeparationOptions& o,
                       double voxel_mm3, PieceSplit& s) {
  const int first_auto = s.first_unseeded;
  for (int pass = 0; pass < 8; ++pass) {
    std::vector<std::int64_t> size(static_cast<std::size_t>(s.count), 0);
    for (std::size_t v : order) ++size[static_cast<std::size_t>(s.piece[v])];
    std::map<std::pair<int, int>, std::int64_t> contact;
    for (std::size_t v : order) {
      const int p = s.piece[v];
      // A part split off by a thickness jump alone must be a bone, not the ragged edge of one (a flat end's
      // rim, patches of a thin-cortex mask on a thick bone): at least min_jump_piece_voxels voxels.
      const double least = s.from_jump[static_cast<std::size_t>(p)]
                               ? std::max(o.min_split_piece_mm3, o.min_jump_piece_voxels * voxel_mm3)
                               : o.min_split_piece_mm3;
      if (p < first_auto || static_cast<double>(size[static_cast<std::size_t>(p)]) * voxel_mm3 >= least) continue;
      st.nb.for_each(v, [&](std::size_t w, std::size_t) {
        if (s.piece[w] >= first_auto && s.piece[w] != p) ++contact[{p, s.piece[w]}];
      });
    }
    if (contact.empty()) break;
    std::map<int, std::pair<std::int64_t, int>> target;  // small piece -> (contact, neighbour)
    for (const auto& [k, c] : contact) {
      auto& t = target[k.first];
      if (c > t.first) t = {c, k.second};
    }
    std::vector<int> remap(static_cast<std::size_t>(s.count));
    std::iota(remap.begin(), remap.end(), 0);
    for (const auto& [p, t] : target) {
      // Merge into the neighbour unless the neighbour itself merges into p (keep the larger).
      if (target.count(t.second) && target[t.second].second == p &&
          size[static_cast<std::size_t>(p)] > size[static_cast<std::size_t>(t.second)])
        continue;
      remap[static_cast<std::size_t>(p)] = t.second;
    }
    for (std::size_t v : order) {
      int p = s.piece[v];
      for (int hop = 0; hop < 64 && remap[static_cast<std::size_t>(p)] != p; ++hop)
        p = remap[static_cast<std::size_t>(p)];
      s.piece[v] = p;
    }
  }
}

// The non-empty pieces numbered 1 … n (landmark pieces first) into r.labels and r.bones with their
// statistics; returns per bone the landmark it holds (−1: none). Voxels left unlabelled leave `order`.
std::vector<int> number_bones(const Grid& grid, std::vector<std::size_t>& order, const PieceSplit& s,
                              double min_piece_mm3, BoneSeparationResult& r) {
  std::vector<std::int64_t> psize(static_cast<std::size_t>(s.count), 0);
  for (std::size_t v : order) ++psize[static_cast<std::size_t>(s.piece[v])];
  std::vector<int> label_of(static_cast<std::size_t>(s.count), 0);
  // A label map holds 255 bones. A mask broken into more pieces (a thin cortex at coarse voxels) keeps its 255
  // largest, the landmarks' first, and leaves the rest unlabelled, as it leaves specks: said in the warnings.
  std::vector<int> present;
  for (int p = 0; p < s.count; ++p)
    if (psize[static_cast<std::size_t>(p)] > 0) present.push_back(p);
  constexpr std::size_t kMaxLabels = 255;
  if (present.size() > kMaxLabels) {
    std::stable_sort(present.begin(), present.end(), [&](int a, int b) {
      const bool sa = s.seed[static_cast<std::size_t>(a)] >= 0, sb = s.seed[static_cast<std::size_t>(b)] >= 0;
      return sa != sb ? sa : psize[static_cast<std::size_t>(a)] > psize[static_cast<std::size_t>(b)];
    });
    std::int64_t left_voxels = 0;
    for (std::size_t k = kMaxLabels; k < present.size(); ++k)
      left_voxels += psize[static_cast<std::size_t>(present[k])];
    const double voxel_mm3 = grid.g.voxel_volume_mm3();
    r.warnings.push_back(fmt::format(
        "bone separation: {} pieces of at least min_piece_mm3 = {} mm3, more than the 255 a label map holds; the {} "
        "smallest (each at most {:.1f} mm3, {:.0f} mm3 in all) are left unlabelled, as specks are (a bone mask "
        "broken into fragments: raise min_piece_mm3 or lower bone_mask.thin_cortex_low_hu)",
        present.size(), min_piece_mm3, present.size() - kMaxLabels,
        static_cast<double>(psize[static_cast<std::size_t>(present[kMaxLabels])]) * voxel_mm3,
        static_cast<double>(left_voxels) * voxel_mm3));
    present.resize(kMaxLabels);
    std::sort(present.begin(), present.end());
  }
  int labels = 0;
  for (int p : present) label_of[static_cast<std::size_t>(p)] = ++labels;
  r.split_pieces = labels;
  r.bones.resize(static_cast<std::size_t>(labels));
  std::vector<int> bone_seed(static_cast<std::size_t>(labels), -1);
  for (int p = 0; p < s.count; ++p)
    if (const int l = label_of[static_cast<std::size_t>(p)]; l > 0) {
      bone_seed[static_cast<std::size_t>(l - 1)] = s.seed[static_cast<std::size_t>(p)];
      r.bones[static_cast<std::size_t>(l - 1)].cut_at_bend =
          !s.at_bend.empty() && s.at_bend[static_cast<std::size_t>(p)];
    }
  for (std::size_t v : order)
    r.labels.voxels[v] = static_cast<std::uint8_t>(label_of[static_cast<std::size_t>(s.piece[v])]);
  std::erase_if(order, [&](std::size_t v) { return r.labels.voxels[v] == 0; });
  gather_bone_statistics(grid, order, r);
  return bone_seed;
}

// 2. Pieces: a seeded flood in the pieces holding landmarks, the merge-tree watershed elsewhere, then small
// split-off parts merged back. `order`: the kept voxels by decreasing distance.
PieceSplit split_pieces(const std::vector<std::size_t>& order, const LabelMap& kept, const std::vector<float>& dt,
                        const ThicknessJump& jump, const PlacedSeeds& placed, const BoneSeparationOptions& o) {
  const ImageGeometry& g = kept.geometry;
  const double min_spacing = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  const double floor_mm = 0.5 * min_spacing;
  const Steps st(g);
  PieceSplit s;
  s.piece.assign(kept.voxels.size(), -1);
  start_seed_pieces(placed, s);
  geodesic_flood(kept, dt, st, floor_mm, s.piece, placed.voxel);
  MergeTree tree =
      merge_tree(order, s.piece, dt, st, jump, o.constriction_ratio, o.min_split_depth_voxels * min_spacing);
  pieces_from_basins(order, tree, kept, dt, st, floor_mm, s);
  merge_small_parts(order, st, o, g.voxel_volume_mm3(), s);
  return s;
}

// 2b. Limb pieces bent at a joint with no gap (bend_split.h): the unseeded pieces lying off the midline (the
// midline bones — a V-shaped furcula, the column's curve — bend without joints). Cuts are listed in warnings.
void split_lateral_bends(const Grid& grid, const std::vector<std::size_t>& order, const std::vector<float>& dt,
                         const BoneSeparationOptions& o, BoneSeparationResult& r, PieceSplit& s) {
  std::vector<std::vector<std::size_t>> voxels(static_cast<std::size_t>(s.count));
  for (std::size_t v : order)
    if (s.piece[v] >= 0) voxels[static_cast<std::size_t>(s.piece[v])].push_back(v);
  const double min_volume = 4.0 * o.min_split_piece_mm3, voxel_mm3 = grid.g.voxel_volume_mm3();
  BendSplitOptions bo;
  bo.min_turn_deg = o.bend_turn_deg;
  const int pieces_before = s.count;
  s.at_bend.assign(static_cast<std::size_t>(s.count), 0);
  for (int p = s.first_unseeded; p < pieces_before; ++p) {
    const auto& vox = voxels[static_cast<std::size_t>(p)];
    if (static_cast<double>(vox.size()) * voxel_mm3 < min_volume) continue;
    dvec3 c(0.0);
    for (std::size_t v : vox) c += grid.point(v);
    c /= static_cast<double>(vox.size());
    if (std::abs(r.axes.midsagittal.signed_distance(c)) <= o.midline_fraction * r.axes.body_length_mm) continue;
    // A chain of bones is long: a piece shorter than 0.15 of the body holds one bone or a fragment.
    double reach = 0.0;
    for (std::size_t v : vox) reach = std::max(reach, glm::length(grid.point(v) - c));
    if (2.0 * reach < 0.15 * r.axes.body_length_mm) continue;
    for (const BendCut& cut : split_at_bends(grid.g, dt, vox, p, s.piece, s.count, bo)) {
      s.seed.push_back(-1);
      s.from_jump.push_back(0);
      s.at_bend.push_back(1);
      s.at_bend[static_cast<std::size_t>(cut.piece)] = 1;
      r.warnings.push_back(
          fmt::format("a limb piece is cut where its centreline turns {:.0f} deg at {} (bones that "
                      "touch at a joint)",
                      cut.turn_deg, fmt_point(cut.where)));
    }
  }
}

// 3a. The midsagittal plane when none is given: the principal plane (through centroid c, of covariance
// `cov`) about which the mask mirrors best (the fraction of mirrored voxels on bone, every stride-th voxel).
Plane mirror_plane(const Grid& grid, const std::vector<std::size_t>& order, const LabelMap& kept, const dvec3& c,
                   const Eigen::Matrix3d& cov, std::size_t stride, std::vector<std::string>& warnings) {
  const ImageGeometry& g = grid.g;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  double best = -1;
  Plane plane;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = eig.eigenvectors().col(k);
    const Plane cand{glm::normalize(dvec3(e.x(), e.y(), e.z())), c};
    std::size_t hit = 0, tried = 0;
    for (std::size_t q = 0; q < order.size(); q += stride) {
      const dvec3 m = g.physical_to_index(cand.reflect(grid.point(order[q])));
      const std::int64_t i = std::llround(m.x), j = std::llround(m.y), kk = std::llround(m.z);
      ++tried;
      if (i >= 0 && j >= 0 && kk >= 0 && i < g.dims[0] && j < g.dims[1] && kk < g.dims[2] &&
          kept.voxels[g.linear_index(i, j, kk)])
        ++hit;
    }
    const double score = static_cast<double>(hit) / static_cast<double>(std::max<std::size_t>(1, tried));
    if (score > best) best = score, plane = cand;
  }
  // Left is +x of LPS when the specimen lies in the patient frame (surface/symmetry_plane.h).
  if (plane.normal.x < 0) plane.normal = -plane.normal;
  warnings.push_back(
      fmt::format("midsagittal plane estimated from the bone mask (mirror overlap {:.2f}); pass the "
                  "fitted symmetry plane for a better one",
                  best));
  return plane;
}

// 3b. Head or tail: the skull, the end piece of the head, outweighs the pygostyle, the end piece of the
// tail. Compared: sizeable (0.2 % of the skeleton) midline connected pieces at the two ends of the axis,
// taken before any splitting, so that a skull split at a thickness jump (thin braincase, thick bill) does
// not turn the comparison around. When the two differ by less than twice, the reach of the midline decides
// (below). Flips ax.anterior when the tail end is heavier (or reaches farther); sets ax.evidence.
void orient_anterior(const Grid& grid, const std::vector<std::size_t>& order, const ConnectedPieces& pieces,
                     double midline_fraction, BodyAxes& ax, std::vector<std::string>& warnings) {
  const double voxel_mm3 = grid.g.voxel_volume_mm3();
  const std::size_t ncomp = pieces.size.size();
  std::vector<dvec3> comp_centroid(ncomp, dvec3(0.0));
  std::vector<double> comp_mm3(ncomp, 0.0);
  for (std::size_t v : order) {
    const auto c = static_cast<std::size_t>(pieces.piece[v]);
    comp_centroid[c] += grid.point(v);
    comp_mm3[c] += voxel_mm3;
  }
  double total = 0;
  for (const double v : comp_mm3) total += v;
  // Where a sizeable midline piece lies along the anterior axis; nullopt for any other piece.
  auto midline_position = [&](std::size_t i) -> std::optional<double> {
    if (comp_mm3[i] <= 0.0 || comp_mm3[i] < 0.002 * total) return std::nullopt;
    const dvec3 centroid = comp_centroid[i] / (comp_mm3[i] / voxel_mm3);
    if (std::abs(ax.midsagittal.signed_distance(centroid)) > midline_fraction * ax.body_length_mm) return std::nullopt;
    return glm::dot(centroid - ax.origin, ax.anterior);
  };
  int front = -1, back = -1;
  double t_front = -1e300, t_back = 1e300;
  for (std::size_t i = 0; i < ncomp; ++i) {
    const std::optional<double> t = midline_position(i);
    if (!t) continue;
    if (*t > t_front) t_front = *t, front = static_cast<int>(i);
    if (*t < t_back) t_back = *t, back = static_cast<int>(i);
  }
  if (front < 0 || front == back) {
    warnings.push_back(
        "fewer than two sizeable midline pieces: anterior cannot be told from posterior (taken as the principal "
        "axis)");
    ax.evidence = "no two sizeable midline end pieces";
    return;
  }
  // The extreme piece itself can be a fragment of the end bone (a bill tip cut off by the threshold, a few mm
  // beyond the skull): compare, at each end, the largest midline piece within 4 % of the body length of the
  // extreme one (8 mm on the phantom; the next bone inward, a sternum behind a short tail, lies farther).
  double head_mm3 = 0.0, tail_mm3 = 0.0;
  const double window = 0.04 * ax.body_length_mm;
  for (std::size_t i = 0; i < ncomp; ++i) {
    const std::optional<double> t = midline_position(i);
    if (!t) continue;
    if (*t >= t_front - window) head_mm3 = std::max(head_mm3, comp_mm3[i]);
    if (*t <= t_back + window) tail_mm3 = std::max(tail_mm3, comp_mm3[i]);
  }
  const std::string volumes =
      fmt::format("largest midline pieces at the ends: {:.0f} mm3 (head end) vs {:.0f} mm3 (tail end)",
                  std::max(head_mm3, tail_mm3), std::min(head_mm3, tail_mm3));
  if (std::max(head_mm3, tail_mm3) >= 2.0 * std::min(head_mm3, tail_mm3)) {
    if (tail_mm3 > head_mm3) ax.anterior = -ax.anterior;
    ax.evidence = volumes;
    return;
  }
  // End pieces alike in volume (a pygostyle fused to the synsacrum rivals the skull, or a skull in pieces): the
  // head is the end that reaches farther from the skeleton's centroid along the midline, the neck and skull
  // beyond the trunk against the short tail (the sample phantom's midline bone reaches 113 mm forward of it and
  // 45 mm back). Reach: the 1st and 99th percentiles of the midline voxels along the axis.
  std::vector<double> along;
  for (std::size_t v : order) {
    const dvec3 p = grid.point(v);
    if (std::abs(ax.midsagittal.signed_distance(p)) <= midline_fraction * ax.body_length_mm)
      along.push_back(glm::dot(p - ax.origin, ax.anterior));
  }
  if (along.size() < 2) {
    ax.evidence = volumes;
    warnings.push_back("the midline end pieces differ little in volume (" + volumes +
                       ") and the midline holds too few voxels to compare its reach: anterior may be reversed; pass "
                       "landmarks (skull, pygostyle) to be sure");
    return;
  }
  std::sort(along.begin(), along.end());
  const double forward = along[along.size() - 1 - along.size() / 100], backward = -along[along.size() / 100];
  if (backward > forward) ax.anterior = -ax.anterior;
  ax.evidence = fmt::format(
      "{}, too alike; the midline reaches {:.0f} mm from the centroid at the head end, {:.0f} mm "
      "at the tail end",
      volumes, std::max(forward, backward), std::min(forward, backward));
  if (std::max(forward, backward) < 1.5 * std::min(forward, backward))
    warnings.push_back(
        fmt::format("the midline's end pieces and its reach both differ little ({}): anterior may be "
                    "reversed; pass landmarks (skull, pygostyle) to be sure",
                    ax.evidence));
}

// 3. Body axes: left from the midsagittal plane, anterior the long principal axis within it (signed by
// orient_anterior), dorsal = anterior x left.
BodyAxes find_body_axes(const Grid& grid, const std::vector<std::size_t>& order, const ConnectedPieces& pieces,
                        const std::optional<Plane>& midsagittal, double midline_fraction,
                        std::vector<std::string>& warnings) {
  const ImageGeometry& g = grid.g;
  BodyAxes ax;
  dvec3 c(0.0);
  for (std::size_t v : order) c += grid.point(v);
  c /= static_cast<double>(order.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  const std::size_t stride = std::max<std::size_t>(1, order.size() / 200000);
  std::size_t used = 0;
  for (std::size_t q = 0; q < order.size(); q += stride, ++used) {
    const dvec3 d = grid.point(order[q]) - c;
    const Eigen::Vector3d e(d.x, d.y, d.z);
    cov += e * e.transpose();
  }
  cov /= static_cast<double>(used);
  Plane plane;
  if (midsagittal) {
    plane = *midsagittal;
    plane.normal = glm::normalize(plane.normal);
    ax.plane_given = true;
  } else {
    plane = mirror_plane(grid, order, pieces.kept, c, cov, stride, warnings);
  }
  ax.midsagittal = plane;
  ax.left = plane.normal;
  ax.origin = plane.project(c);
  const Eigen::Vector3d n(ax.left.x, ax.left.y, ax.left.z);
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - n * n.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> in_plane(P * cov * P);
  const Eigen::Vector3d e = in_plane.eigenvectors().col(2);
  ax.anterior = glm::normalize(dvec3(e.x(), e.y(), e.z()));
  std::vector<double> along;
  along.reserve(order.size() / stride + 1);
  for (std::size_t q = 0; q < order.size(); q += stride)
    along.push_back(glm::dot(grid.point(order[q]) - ax.origin, ax.anterior));
  std::sort(along.begin(), along.end());
  const double lo = along[along.size() / 100], hi = along[along.size() - 1 - along.size() / 100];
  ax.body_length_mm = std::max(hi - lo, std::min({g.spacing.x, g.spacing.y, g.spacing.z}));
  orient_anterior(grid, order, pieces, midline_fraction, ax, warnings);
  ax.dorsal = glm::cross(ax.anterior, ax.left);
  return ax;
}

// 4. Gaps between bones: a multi-source Dijkstra over the grid (26-neighbour steps, mm) out to
// max_joint_gap_mm; where two bones' fronts meet, their gap is at most the sum of the two distances and the
// step between. Adjacent bones (a split) meet at distance 0 + one step. gap[a][b], a, b = label − 1.
std::vector<std::vector<double>> bone_gaps(const std::vector<std::size_t>& order, const LabelMap& labels,
                                           std::size_t nbones, double max_joint_gap_mm) {
  const Steps st(labels.geometry);
  std::vector<std::vector<double>> gap(nbones, std::vector<double>(nbones, std::numeric_limits<double>::infinity()));
  const float reach = static_cast<float>(max_joint_gap_mm);  // each front goes this far: gaps up to 2x are seen
  std::vector<float> dist(labels.voxels.size(), kInfF);
  std::vector<std::uint8_t> owner(labels.voxels.size(), 0);
  for (std::size_t v : order) {
    dist[v] = 0;
    owner[v] = labels.voxels[v];
  }
  volume::grid_dijkstra(st.nb, dist, order, [&](std::size_t v, float dv, std::size_t w, std::size_t n) {
    if (owner[w] && owner[w] != owner[v]) {
      double& gg = gap[owner[v] - 1u][owner[w] - 1u];
      gg = std::min(gg, static_cast<double>(dv + st.mm[n] + dist[w]));
      gap[owner[w] - 1u][owner[v] - 1u] = gg;
      return false;
    }
    const float nd = dv + st.mm[n];
    if (!(nd < dist[w] && nd <= reach)) return false;
    dist[w] = nd;
    owner[w] = owner[v];
    return true;
  });
  return gap;
}

// 5. Names from the bones' features and gaps (bone_naming.h); landmark bones keep their landmark's name.
BoneNaming name_bones(const std::vector<std::vector<double>>& gap, const std::vector<int>& bone_seed,
                      const PlacedSeeds& placed, const BoneSeparationOptions& o, double min_spacing,
                      BoneSeparationResult& r) {
  const BodyAxes& ax = r.axes;
  const std::size_t nbones = r.bones.size();
  std::vector<PieceFeatures> features(nbones);
  for (std::size_t i = 0; i < nbones; ++i) {
    const auto& b = r.bones[i];
    features[i].volume_mm3 = b.volume_mm3;
    features[i].body = b.body;
    features[i].axis_body = {glm::dot(b.main_axis, ax.anterior), glm::dot(b.main_axis, ax.left),
                             glm::dot(b.main_axis, ax.dorsal)};
    features[i].length_mm = b.length_mm;
    features[i].breadth_mm = b.breadth_mm;
    features[i].cut_at_bend = b.cut_at_bend;
    if (bone_seed[i] >= 0) features[i].fixed_name = placed.seeds[static_cast<std::size_t>(bone_seed[i])].name;
  }
  // Separate 26-connected pieces lie at least two voxel steps apart; split parts of one piece one step.
  BoneNamingOptions naming_options{o.midline_fraction, o.max_joint_gap_mm, o.cervical_count, placed.unplaced,
                                   1.9 * min_spacing};
  BoneNaming naming = name_bone_pieces(features, gap, ax.body_length_mm, naming_options);
  for (std::size_t i = 0; i < nbones; ++i) {
    r.bones[i].name = naming.names[i];
    r.bones[i].reason = naming.reasons[i];
    r.bones[i].from_seed = bone_seed[i] >= 0;
  }
  r.missing.insert(r.missing.end(), naming.missing.begin(), naming.missing.end());
  return naming;
}

// 6. Fragments merged into the bone they belong to (naming.part_of); labels renumbered without gaps.
void merge_fragments(const Grid& grid, const std::vector<std::size_t>& order, const BoneNaming& naming,
                     BoneSeparationResult& r) {
  if (std::none_of(naming.part_of.begin(), naming.part_of.end(), [](const std::string& n) { return !n.empty(); }))
    return;
  const std::size_t nbones = r.bones.size();
  std::map<std::string, std::uint8_t> label_of_name;
  for (const auto& b : r.bones)
    if (!b.name.empty()) label_of_name[b.name] = b.label;
  std::vector<std::uint8_t> into(nbones + 1, 0);
  std::vector<std::string> merged_reason(nbones + 1);
  for (std::size_t i = 0; i < nbones; ++i) {
    into[i + 1] = static_cast<std::uint8_t>(i + 1);
    if (const auto it = label_of_name.find(naming.part_of[i]); it != label_of_name.end()) {
      into[i + 1] = it->second;
      merged_reason[it->second] += fmt::format("{}piece {} ({:.0f} mm3)", merged_reason[it->second].empty() ? "" : ", ",
                                               i + 1, r.bones[i].volume_mm3);
    }
  }
  std::vector<std::uint8_t> renumber(nbones + 1, 0);
  std::vector<SeparatedBone> kept;
  for (std::size_t l = 1; l <= nbones; ++l)
    if (into[l] == l) {
      renumber[l] = static_cast<std::uint8_t>(kept.size() + 1);
      kept.push_back(r.bones[l - 1]);
      if (!merged_reason[l].empty()) kept.back().reason += "; joined by its fragments " + merged_reason[l];
    }
  for (std::size_t v : order) r.labels.voxels[v] = renumber[into[r.labels.voxels[v]]];
  r.bones = std::move(kept);
  gather_bone_statistics(grid, order, r);
  for (auto& b : r.bones) b.body = r.axes.to_body(b.centroid);
}

}  // namespace

BoneSeparationResult separate_bones(const LabelMap& mask, const std::optional<Plane>& midsagittal,
                                    const std::vector<BoneSeed>& seeds, const BoneSeparationOptions& o,
                                    const ProgressCallback& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string e = o.validate(); !e.empty()) throw ConfigError("bone separation: " + e);
  const ImageGeometry& g = mask.geometry;
  if (mask.voxels.size() != static_cast<std::size_t>(g.voxel_count()))
    throw InvalidInputError(fmt::format("bone separation: the bone mask holds {} voxels, its geometry {}",
                                        mask.voxels.size(), g.voxel_count()));
  const Grid grid(g);
  const double min_spacing = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  BoneSeparationResult r;
  r.labels.geometry = g;
  r.labels.voxels.assign(mask.voxels.size(), 0);

  // 1. Connected pieces, their small holes filled; the distance transform and the thickness.
  ConnectedPieces pieces = connected_pieces(mask, o.min_piece_mm3, r);
  report_progress(progress, "bone separation", 0.1);
  if (o.max_hole_mm3 > 0.0) r.filled_holes_mm3 = fill_small_holes(pieces, o.max_hole_mm3);
  const std::vector<float> dt = volume::distance_to_background_mm(pieces.kept);
  // The thickness whose jumps cut bones is the inscribed-ball radius: a half voxel of margin covers the
  // outermost voxels (it may reach one voxel into a touching thinner bone, which moves the jump by that voxel).
  const std::vector<float> ball = o.thickness_jump_ratio > 0.0
                                      ? volume::inscribed_ball_radius_mm(pieces.kept, dt, 0.5 * min_spacing)
                                      : std::vector<float>(mask.voxels.size(), 0.0f);
  const ThicknessJump jump{ball, o.thickness_jump_ratio, o.min_jump_voxels * min_spacing};
  report_progress(progress, "bone separation", 0.25);

  // 2. Landmarks placed, pieces split, bones numbered.
  const PlacedSeeds placed = place_seeds(seeds, pieces.kept, o, r.missing);
  std::vector<std::size_t> order;
  for (std::size_t v = 0; v < pieces.kept.voxels.size(); ++v)
    if (pieces.kept.voxels[v]) order.push_back(v);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return dt[x] > dt[y]; });
  // 3. Body axes (from the connected pieces: the splits do not change them).
  r.axes = find_body_axes(grid, order, pieces, midsagittal, o.midline_fraction, r.warnings);
  PieceSplit split = split_pieces(order, pieces.kept, dt, jump, placed, o);
  if (o.bend_turn_deg > 0.0) split_lateral_bends(grid, order, dt, o, r, split);
  report_progress(progress, "bone separation", 0.5);
  const std::vector<int> bone_seed = number_bones(grid, order, split, o.min_piece_mm3, r);
  for (auto& b : r.bones) b.body = r.axes.to_body(b.centroid);
  report_progress(progress, "bone separation", 0.7);

  // 4. Gaps between bones.
  const std::vector<std::vector<double>> gap = bone_gaps(order, r.labels, r.bones.size(), o.max_joint_gap_mm);
  report_progress(progress, "bone separation", 0.9);

  // 5. Names; 6. fragments merged; 7. a merged vertebral column partitioned.
  const BoneNaming naming = name_bones(gap, bone_seed, placed, o, min_spacing, r);
  merge_fragments(grid, order, naming, r);
  split_merged_column(grid, order, o.cervical_count, r);
  for (const auto& b : r.bones)
    if (b.name.empty())
      r.warnings.push_back(fmt::format("piece {} ({:.0f} mm3 at {}) is not named: {}", b.label, b.volume_mm3,
                                       fmt_point(b.centroid), b.reason));
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report_progress(progress, "bone separation", 1.0);
  return r;
}

LabelMap single_bone_mask(const BoneSeparationResult& result, std::uint8_t label, std::int64_t margin) {
  if (label == 0 || label > result.bones.size())
    throw InvalidInputError(
        fmt::format("bone separation: no bone has label {} (labels 1 ... {})", label, result.bones.size()));
  const SeparatedBone& b = result.bones[label - 1u];
  const ImageGeometry& g = result.labels.geometry;
  std::array<std::int64_t, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max<std::int64_t>(0, b.bbox_min[a] - margin);
    hi[a] = std::min<std::int64_t>(g.dims[a], b.bbox_max[a] + margin + 1);
  }
  LabelMap out;
  out.geometry = g;
  out.geometry.dims = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
  out.geometry.origin = g.index_to_physical(dvec3(lo[0], lo[1], lo[2]));
  out.voxels.assign(static_cast<std::size_t>(out.geometry.voxel_count()), 0);
  std::size_t n = 0;
  std::int64_t count = 0;
  for (std::int64_t k = lo[2]; k < hi[2]; ++k)
    for (std::int64_t j = lo[1]; j < hi[1]; ++j)
      for (std::int64_t i = lo[0]; i < hi[0]; ++i, ++n)
        if (result.labels.voxels[g.linear_index(i, j, k)] == label) out.voxels[n] = 1, ++count;
  if (count == 0) throw InvalidInputError(fmt::format("bone separation: label {} ('{}') has no voxel", label, b.name));
  return out;
}

}  // namespace ivorybill::rig
