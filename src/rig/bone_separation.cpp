#include "rig/bone_separation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <queue>
#include <set>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "core/error.h"
#include "rig/bone_naming.h"
#include "rig/vertebral_column.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr float kInfF = std::numeric_limits<float>::infinity();

std::string fmt_point(const dvec3& p) { return fmt::format("({:.1f}, {:.1f}, {:.1f}) mm LPS", p.x, p.y, p.z); }

// The 26 neighbour offsets and their lengths in mm.
struct Neighbours {
  std::array<std::array<int, 3>, 26> off{};
  std::array<std::int64_t, 26> step{};
  std::array<float, 26> mm{};
  Neighbours(const ImageGeometry& g) {
    int n = 0;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (!di && !dj && !dk) continue;
          off[n] = {di, dj, dk};
          step[n] = (dk * g.dims[1] + dj) * g.dims[0] + di;
          mm[n] = static_cast<float>(glm::length(dvec3(di, dj, dk) * g.spacing));
          ++n;
        }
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
  bool inside(const std::array<std::int64_t, 3>& c, const std::array<int, 3>& o) const {
    const std::int64_t i = c[0] + o[0], j = c[1] + o[1], k = c[2] + o[2];
    return i >= 0 && j >= 0 && k >= 0 && i < ni && j < nj && k < nk;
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
  const ColumnPartition part =
      partition_column(column_levels(r.labels, spine_label, r.axes.anterior, r.axes.left), po);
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
  const std::uint8_t neck = part.neck_end >= 0 ? add("neck", "anterior, narrower part of the vertebral column "
                                                                 "(its vertebrae not separable): " + part.evidence)
                                               : 0;
  const std::uint8_t syn = part.synsacrum_begin >= 0 ? add("synsacrum", "posterior, wider part of the vertebral "
                                                                        "column: " + part.evidence)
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
    note("cervical_1:", fmt::format("the neck is labelled as one bone, 'neck' ({} vertebrae not separable)", cervical_count));
    for (int k = 2; k <= cervical_count; ++k) note(fmt::format("cervical_{}:", k), "see cervical_1");
  }
  if (syn)
    r.missing.erase(std::remove_if(r.missing.begin(), r.missing.end(),
                                   [](const std::string& m) { return m.rfind("synsacrum:", 0) == 0; }),
                    r.missing.end());
}

// 1-D squared distance transform with sites at f == 0 (and virtual background sites just outside both
// ends, so the box border counts as background); Felzenszwalb & Huttenlocher 2012, alg. 1.
void edt_line(const std::vector<float>& f, std::int64_t n, double step, std::vector<double>& buf_z,
              std::vector<float>& out) {
  // Positions: -1 (virtual), 0..n-1, n (virtual).
  std::int64_t k = 0;
  auto pos = [](std::int64_t q) { return static_cast<double>(q); };
  auto fv = [&](std::int64_t q) -> double { return (q < 0 || q >= n) ? 0.0 : f[static_cast<std::size_t>(q)]; };
  std::vector<std::int64_t> v(static_cast<std::size_t>(n + 2));
  buf_z.resize(static_cast<std::size_t>(n + 3));
  v[0] = -1;
  buf_z[0] = -INFINITY;
  buf_z[1] = INFINITY;
  for (std::int64_t q = 0; q <= n; ++q) {
    if (q < n && f[static_cast<std::size_t>(q)] == kInfF) continue;
    const double fq = fv(q), qs = pos(q) * step;
    double s;
    while (true) {
      const std::int64_t p = v[static_cast<std::size_t>(k)];
      const double ps = pos(p) * step;
      s = ((fq + qs * qs) - (fv(p) + ps * ps)) / (2 * (qs - ps));
      if (s <= buf_z[static_cast<std::size_t>(k)] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    buf_z[static_cast<std::size_t>(k)] = s;
    buf_z[static_cast<std::size_t>(k + 1)] = INFINITY;
  }
  std::int64_t j = 0;
  out.resize(static_cast<std::size_t>(n));
  for (std::int64_t q = 0; q < n; ++q) {
    while (buf_z[static_cast<std::size_t>(j + 1)] < pos(q) * step) ++j;
    const double dq = (pos(q) - pos(v[static_cast<std::size_t>(j)])) * step;
    out[static_cast<std::size_t>(q)] = static_cast<float>(dq * dq + fv(v[static_cast<std::size_t>(j)]));
  }
}

// Distance (mm) from each voxel centre to the nearest background voxel centre (0 on background).
std::vector<float> distance_to_background(const LabelMap& m) {
  const auto& g = m.geometry;
  const std::int64_t n[3] = {g.dims[0], g.dims[1], g.dims[2]};
  std::vector<float> d(m.voxels.size());
  for (std::size_t v = 0; v < d.size(); ++v) d[v] = m.voxels[v] ? kInfF : 0.0f;
  std::vector<float> line, out;
  std::vector<double> bz;
  const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    line.resize(static_cast<std::size_t>(n[axis]));
    for (std::int64_t u = 0; u < n[a1]; ++u)
      for (std::int64_t w = 0; w < n[a2]; ++w) {
        const std::int64_t base = u * stride[a1] + w * stride[a2];
        bool any = false;
        for (std::int64_t q = 0; q < n[axis]; ++q) {
          line[static_cast<std::size_t>(q)] = d[static_cast<std::size_t>(base + q * stride[axis])];
          any |= line[static_cast<std::size_t>(q)] != 0.0f;
        }
        if (!any) continue;
        edt_line(line, n[axis], g.spacing[axis], bz, out);
        for (std::int64_t q = 0; q < n[axis]; ++q)
          d[static_cast<std::size_t>(base + q * stride[axis])] = out[static_cast<std::size_t>(q)];
      }
  }
  for (auto& x : d) x = std::sqrt(x);
  return d;
}

struct UnionFind {
  std::vector<int> parent;
  int make() {
    parent.push_back(static_cast<int>(parent.size()));
    return parent.back();
  }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  }
};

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
          {"voxels", voxel_count},
          {"volume_mm3", volume_mm3},
          {"centroid_mm", v(centroid)},
          {"body_mm", v(body)},
          {"length_mm", length_mm}};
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
  const Neighbours nb(g);
  const double voxel_mm3 = g.voxel_volume_mm3();
  const double min_spacing = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  BoneSeparationResult r;
  r.labels.geometry = g;
  r.labels.voxels.assign(mask.voxels.size(), 0);

  // 1. Connected pieces.
  std::vector<int> comp(mask.voxels.size(), -1);
  std::vector<std::int64_t> comp_size;
  {
    std::vector<std::size_t> queue;
    for (std::size_t v0 = 0; v0 < mask.voxels.size(); ++v0) {
      if (!mask.voxels[v0] || comp[v0] >= 0) continue;
      const int c = static_cast<int>(comp_size.size());
      comp_size.push_back(0);
      queue.assign(1, v0);
      comp[v0] = c;
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const std::size_t v = queue[q];
        ++comp_size.back();
        const auto at = grid.ijk(v);
        for (int n = 0; n < 26; ++n) {
          if (!grid.inside(at, nb.off[n])) continue;
          const auto w = static_cast<std::size_t>(static_cast<std::int64_t>(v) + nb.step[n]);
          if (mask.voxels[w] && comp[w] < 0) {
            comp[w] = c;
            queue.push_back(w);
          }
        }
      }
    }
  }
  if (comp_size.empty()) throw InvalidInputError("bone separation: the bone mask is empty (no nonzero voxel)");
  std::vector<bool> comp_kept(comp_size.size());
  for (std::size_t c = 0; c < comp_size.size(); ++c) {
    comp_kept[c] = static_cast<double>(comp_size[c]) * voxel_mm3 >= o.min_piece_mm3;
    if (comp_kept[c])
      ++r.connected_pieces;
    else
      r.dropped_mm3 += static_cast<double>(comp_size[c]) * voxel_mm3;
  }
  if (r.connected_pieces == 0)
    throw InvalidInputError(
        fmt::format("bone separation: every piece of the bone mask is below min_piece_mm3 = {} mm3", o.min_piece_mm3));
  report_progress(progress, "bone separation", 0.1);

  // Kept voxels and their distance to the background.
  LabelMap kept = mask;
  for (std::size_t v = 0; v < kept.voxels.size(); ++v)
    kept.voxels[v] = (mask.voxels[v] && comp_kept[static_cast<std::size_t>(comp[v])]) ? 1 : 0;
  // Holes: background enclosed by bone (6-connected, not reaching the volume's border) is the marrow or
  // air inside a cortex whose wall the threshold kept; up to max_hole_mm3 it is bone, of the piece around it.
  if (o.max_hole_mm3 > 0.0) {
    std::vector<char> seen(kept.voxels.size(), 0);
    std::vector<std::size_t> hole;
    for (std::size_t v0 = 0; v0 < kept.voxels.size(); ++v0) {
      if (kept.voxels[v0] || seen[v0]) continue;
      hole.assign(1, v0);
      seen[v0] = 1;
      bool border = false;
      int around = -1;
      for (std::size_t q = 0; q < hole.size(); ++q) {
        const auto at = grid.ijk(hole[q]);
        for (int a = 0; a < 3; ++a)
          for (const int d : {-1, 1}) {
            std::array<int, 3> off{0, 0, 0};
            off[a] = d;
            if (!grid.inside(at, off)) {
              border = true;
              continue;
            }
            const std::size_t w = g.linear_index(at[0] + off[0], at[1] + off[1], at[2] + off[2]);
            if (kept.voxels[w]) {
              around = comp[w];
              continue;
            }
            if (!seen[w]) seen[w] = 1, hole.push_back(w);
          }
      }
      if (border || around < 0 || static_cast<double>(hole.size()) * voxel_mm3 > o.max_hole_mm3) continue;
      for (const std::size_t v : hole) kept.voxels[v] = 1, comp[v] = around;
      r.filled_holes_mm3 += static_cast<double>(hole.size()) * voxel_mm3;
    }
  }
  const std::vector<float> dt = distance_to_background(kept);
  // Local thickness (Hildebrand & Rueegsegger 1997): per voxel, the radius of the largest inscribed ball
  // (centred anywhere) that covers it. Unlike the distance itself it does not fall toward a bone's surface, so
  // it is a property of the bone: where a thin bone meets a thick one (a scapula's blade at the humeral head,
  // a radius along the humerus of a folded wing) it jumps, while it varies smoothly along a tapering shaft.
  std::vector<float> thick(mask.voxels.size(), 0.0f);
  if (o.thickness_jump_ratio > 0.0) {
    std::vector<std::size_t> centres;
    for (std::size_t v = 0; v < kept.voxels.size(); ++v)
      if (kept.voxels[v]) centres.push_back(v);
    std::stable_sort(centres.begin(), centres.end(), [&](std::size_t x, std::size_t y) { return dt[x] > dt[y]; });
    for (const std::size_t v : centres) {
      const float r = dt[v];
      if (thick[v] >= r) continue;  // covered by a ball at least as large (painted first): nothing new here
      const auto at = grid.ijk(v);
      // r is the distance to the nearest background voxel centre; the surface lies half a voxel nearer, and a
      // ball of radius r leaves out outermost voxels that the discrete surface's bumps put beyond r. Half a
      // voxel more covers them (it may reach one voxel into a touching thinner bone, which moves the jump by
      // that voxel; background voxels painted are never read).
      const float cover = r + static_cast<float>(0.5 * min_spacing);
      std::array<std::int64_t, 3> reach{};
      for (int a = 0; a < 3; ++a) reach[a] = static_cast<std::int64_t>(std::floor(cover / g.spacing[a]));
      for (std::int64_t dk = -reach[2]; dk <= reach[2]; ++dk)
        for (std::int64_t dj = -reach[1]; dj <= reach[1]; ++dj)
          for (std::int64_t di = -reach[0]; di <= reach[0]; ++di) {
            const std::int64_t i = at[0] + di, j = at[1] + dj, k = at[2] + dk;
            if (i < 0 || j < 0 || k < 0 || i >= grid.ni || j >= grid.nj || k >= grid.nk) continue;
            const double d = glm::length(dvec3(di, dj, dk) * g.spacing);
            if (d >= cover) continue;
            float& t = thick[g.linear_index(i, j, k)];
            t = std::max(t, r);
          }
    }
  }
  // Neighbours across a jump of local thickness are no neighbours for the merge tree below.
  const double jump_abs = o.min_jump_voxels * min_spacing;
  auto jump = [&](std::size_t a, std::size_t b) {
    if (o.thickness_jump_ratio <= 0.0) return false;
    const float lo = std::min(thick[a], thick[b]), hi = std::max(thick[a], thick[b]);
    return lo < o.thickness_jump_ratio * hi && hi - lo >= jump_abs;
  };
  report_progress(progress, "bone separation", 0.25);

  // 2a. Landmarks: nearest kept voxel of each, within max_seed_distance_mm.
  std::vector<std::size_t> seed_voxel;
  std::set<int> seeded_comps;
  std::vector<BoneSeed> placed_seeds;
  std::vector<std::string> unplaced_seeds;
  {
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
        r.missing.push_back(s.name + ": " + why);
        unplaced_seeds.push_back(s.name);
        continue;
      }
      placed_seeds.push_back(s);
      seed_voxel.push_back(best_v);
      seeded_comps.insert(comp[best_v]);
    }
  }

  // 2b. Pieces: seeded flood in components holding landmarks, merge-tree watershed elsewhere.
  std::vector<int> piece(mask.voxels.size(), -1);
  std::vector<std::size_t> order;
  for (std::size_t v = 0; v < kept.voxels.size(); ++v)
    if (kept.voxels[v]) order.push_back(v);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return dt[x] > dt[y]; });
  int piece_count = 0;
  std::vector<int> piece_seed;  // landmark index or -1
  // Seeded flood: a geodesic Voronoi partition of the pieces that hold seeds (Dijkstra from all seed voxels
  // at once), each step costing its length divided by the local half-width (the distance transform), so
  // that fronts crawl through a narrow joint and the partition boundary settles there; between touching
  // bones of equal width (the phantom's vertebrae) it lies midway between the seeds. `piece` holds the
  // seeds' piece numbers on entry (-1 elsewhere); voxels not reachable from a seed keep -1.
  const double floor_mm = 0.5 * min_spacing;
  auto flood = [&](std::vector<int>& part, const std::vector<std::size_t>& sources) {
    using Item = std::pair<double, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
    std::vector<double> cost(mask.voxels.size(), std::numeric_limits<double>::infinity());
    for (std::size_t v : sources) {
      cost[v] = 0;
      pq.push({0.0, v});
    }
    while (!pq.empty()) {
      const auto [cv, v] = pq.top();
      pq.pop();
      if (cv > cost[v]) continue;
      const auto at = grid.ijk(v);
      for (int n = 0; n < 26; ++n) {
        if (!grid.inside(at, nb.off[n])) continue;
        const auto w = static_cast<std::size_t>(static_cast<std::int64_t>(v) + nb.step[n]);
        if (!kept.voxels[w]) continue;
        const double cw = cv + nb.mm[n] / std::max<double>(dt[w], floor_mm);
        if (cw < cost[w]) {
          cost[w] = cw;
          part[w] = part[v];
          pq.push({cw, w});
        }
      }
    }
  };
  for (std::size_t s = 0; s < seed_voxel.size(); ++s) {
    const std::size_t v = seed_voxel[s];
    if (piece[v] >= 0) {
      const std::string other =
          placed_seeds[static_cast<std::size_t>(piece_seed[static_cast<std::size_t>(piece[v])])].name;
      throw InvalidInputError(
          fmt::format("bone separation: landmarks '{}' and '{}' fall on the same voxel", other, placed_seeds[s].name));
    }
    piece[v] = piece_count++;
    piece_seed.push_back(static_cast<int>(s));
  }
  flood(piece, seed_voxel);
  // Merge tree on the unseeded components.
  {
    UnionFind uf;
    std::vector<float> peak;
    std::vector<float> sep;       // per basin: the highest saddle at which it was kept apart from a neighbour
    std::vector<char> jump_born;  // per basin: started beside another basin across a jump of local thickness
    std::vector<int> basin(mask.voxels.size(), -1);
    const double depth = o.min_split_depth_voxels * min_spacing;
    std::vector<int> roots;
    for (std::size_t v : order) {
      if (piece[v] >= 0) continue;  // seeded
      const auto at = grid.ijk(v);
      roots.clear();
      bool cut = false;  // a neighbour in a basin lies across a jump of local thickness
      for (int n = 0; n < 26; ++n) {
        if (!grid.inside(at, nb.off[n])) continue;
        const auto w = static_cast<std::size_t>(static_cast<std::int64_t>(v) + nb.step[n]);
        if (basin[w] < 0) continue;
        if (jump(v, w))
          cut = true;
        else
          roots.push_back(uf.find(basin[w]));
      }
      std::sort(roots.begin(), roots.end());
      roots.erase(std::unique(roots.begin(), roots.end()), roots.end());
      if (roots.empty()) {
        basin[v] = uf.make();
        peak.push_back(dt[v]);
        sep.push_back(0.0f);
        jump_born.push_back(cut ? 1 : 0);
        continue;
      }
      std::sort(roots.begin(), roots.end(),
                [&](int x, int y) { return peak[static_cast<std::size_t>(x)] > peak[static_cast<std::size_t>(y)]; });
      int keep = roots[0];
      const double saddle = dt[v];
      for (std::size_t q = 1; q < roots.size(); ++q) {
        const int other = uf.find(roots[q]);
        const int main = uf.find(keep);
        if (other == main) continue;
        const double thinner = std::min(peak[static_cast<std::size_t>(main)], peak[static_cast<std::size_t>(other)]);
        const bool joint = saddle < o.constriction_ratio * thinner && thinner - saddle >= depth;
        if (!joint) {
          uf.parent[static_cast<std::size_t>(other)] = main;
          peak[static_cast<std::size_t>(main)] =
              std::max(peak[static_cast<std::size_t>(main)], peak[static_cast<std::size_t>(other)]);
          sep[static_cast<std::size_t>(main)] =
              std::max(sep[static_cast<std::size_t>(main)], sep[static_cast<std::size_t>(other)]);
          jump_born[static_cast<std::size_t>(main)] |= jump_born[static_cast<std::size_t>(other)];
        } else {
          sep[static_cast<std::size_t>(main)] =
              std::max<float>(sep[static_cast<std::size_t>(main)], static_cast<float>(saddle));
          sep[static_cast<std::size_t>(other)] =
              std::max<float>(sep[static_cast<std::size_t>(other)], static_cast<float>(saddle));
        }
        keep = uf.find(main);
      }
      basin[v] = keep;
    }
    // Basins -> pieces, then small split-off parts back to the neighbour they touch most.
    // Each basin's core (the voxels above the saddle it was separated at, i.e. not in the neck) seeds the
    // same flood as the landmarks: the merge tree decides how many bones there are, the flood where the
    // boundary between them runs (the tree alone hands a whole neck to whichever side reached it first).
    std::map<int, int> basin_piece;
    const int first_auto = piece_count;
    std::vector<char> piece_jump(static_cast<std::size_t>(first_auto), 0);  // per piece: from a jump-born basin
    std::vector<std::size_t> cores;
    std::vector<int> part(mask.voxels.size(), -1);
    for (std::size_t v : order) {
      if (basin[v] < 0) continue;
      const int root = uf.find(basin[v]);
      auto it = basin_piece.find(root);
      if (it == basin_piece.end()) {
        it = basin_piece.emplace(root, piece_count++).first;
        piece_seed.push_back(-1);
        piece_jump.push_back(jump_born[static_cast<std::size_t>(root)]);
      }
      if (dt[v] > sep[static_cast<std::size_t>(root)] || sep[static_cast<std::size_t>(root)] == 0.0f) {
        part[v] = it->second;
        cores.push_back(v);
      }
    }
    flood(part, cores);
    for (std::size_t v : order)
      if (basin[v] >= 0) piece[v] = part[v];
    for (int pass = 0; pass < 8; ++pass) {
      std::vector<std::int64_t> size(static_cast<std::size_t>(piece_count), 0);
      for (std::size_t v : order) ++size[static_cast<std::size_t>(piece[v])];
      std::map<std::pair<int, int>, std::int64_t> contact;
      for (std::size_t v : order) {
        const int p = piece[v];
        // A part split off by a thickness jump alone must be a bone, not the ragged edge of one (a flat end's
        // rim, patches of a thin-cortex mask on a thick bone): at least min_jump_piece_voxels voxels.
        const double least = piece_jump[static_cast<std::size_t>(p)]
                                 ? std::max(o.min_split_piece_mm3, o.min_jump_piece_voxels * voxel_mm3)
                                 : o.min_split_piece_mm3;
        if (p < first_auto || static_cast<double>(size[static_cast<std::size_t>(p)]) * voxel_mm3 >= least) continue;
        const auto at = grid.ijk(v);
        for (int n = 0; n < 26; ++n) {
          if (!grid.inside(at, nb.off[n])) continue;
          const auto w = static_cast<std::size_t>(static_cast<std::int64_t>(v) + nb.step[n]);
          if (piece[w] >= first_auto && piece[w] != p) ++contact[{p, piece[w]}];
        }
      }
      if (contact.empty()) break;
      std::map<int, std::pair<std::int64_t, int>> target;  // small piece -> (contact, neighbour)
      for (const auto& [k, c] : contact) {
        auto& t = target[k.first];
        if (c > t.first) t = {c, k.second};
      }
      std::vector<int> remap(static_cast<std::size_t>(piece_count));
      std::iota(remap.begin(), remap.end(), 0);
      for (const auto& [p, t] : target) {
        // Merge into the neighbour unless the neighbour itself merges into p (keep the larger).
        if (target.count(t.second) && target[t.second].second == p &&
            size[static_cast<std::size_t>(p)] > size[static_cast<std::size_t>(t.second)])
          continue;
        remap[static_cast<std::size_t>(p)] = t.second;
      }
      for (std::size_t v : order) {
        int p = piece[v];
        for (int hop = 0; hop < 64 && remap[static_cast<std::size_t>(p)] != p; ++hop)
          p = remap[static_cast<std::size_t>(p)];
        piece[v] = p;
      }
    }
  }
  report_progress(progress, "bone separation", 0.5);

  // Renumber the non-empty pieces (landmark pieces first) and gather their statistics.
  std::vector<std::int64_t> psize(static_cast<std::size_t>(piece_count), 0);
  for (std::size_t v : order) ++psize[static_cast<std::size_t>(piece[v])];
  std::vector<int> label_of(static_cast<std::size_t>(piece_count), 0);
  int labels = 0;
  for (int p = 0; p < piece_count; ++p)
    if (psize[static_cast<std::size_t>(p)] > 0) label_of[static_cast<std::size_t>(p)] = ++labels;
  if (labels > 255)
    throw InvalidInputError(
        fmt::format("bone separation: {} pieces of at least min_piece_mm3 = {} mm3; a label map holds 255 "
                    "(raise min_piece_mm3 or clean the bone mask)",
                    labels, o.min_piece_mm3));
  r.split_pieces = labels;
  r.bones.resize(static_cast<std::size_t>(labels));
  std::vector<int> bone_seed(static_cast<std::size_t>(labels), -1);
  for (int p = 0; p < piece_count; ++p)
    if (label_of[static_cast<std::size_t>(p)] > 0)
      bone_seed[static_cast<std::size_t>(label_of[static_cast<std::size_t>(p)] - 1)] =
          piece_seed[static_cast<std::size_t>(p)];
  for (std::size_t v : order) r.labels.voxels[v] = static_cast<std::uint8_t>(label_of[static_cast<std::size_t>(piece[v])]);
  gather_bone_statistics(grid, order, r);
  report_progress(progress, "bone separation", 0.6);

  // 3. Body axes.
  BodyAxes& ax = r.axes;
  {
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
      // The principal plane about which the mask mirrors best (fraction of mirrored voxels on bone).
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      double best = -1;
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
      r.warnings.push_back(
          fmt::format("midsagittal plane estimated from the bone mask (mirror overlap {:.2f}); pass the "
                      "fitted symmetry plane for a better one",
                      best));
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
    ax.body_length_mm = std::max(hi - lo, min_spacing);
    // Head or tail: the skull, the end piece of the head, outweighs the pygostyle, the end piece of the
    // tail. Compared: sizeable (0.2 % of the skeleton) midline connected pieces at the two ends of the axis,
    // taken before any splitting, so that a skull split at a thickness jump (thin braincase, thick bill) does
    // not turn the comparison around.
    const std::size_t ncomp = comp_size.size();
    std::vector<dvec3> comp_centroid(ncomp, dvec3(0.0));
    std::vector<double> comp_mm3(ncomp, 0.0);
    for (std::size_t v : order) {
      const auto c = static_cast<std::size_t>(comp[v]);
      comp_centroid[c] += grid.point(v);
      comp_mm3[c] += voxel_mm3;
    }
    double total = 0;
    for (const double v : comp_mm3) total += v;
    // Where a sizeable midline piece lies along the anterior axis; nullopt for any other piece.
    auto midline_position = [&](std::size_t i) -> std::optional<double> {
      if (comp_mm3[i] <= 0.0 || comp_mm3[i] < 0.002 * total) return std::nullopt;
      const dvec3 centroid = comp_centroid[i] / (comp_mm3[i] / voxel_mm3);
      if (std::abs(plane.signed_distance(centroid)) > o.midline_fraction * ax.body_length_mm) return std::nullopt;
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
    // The extreme piece itself can be a fragment of the end bone (a bill tip cut off by the threshold, a few mm
    // beyond the skull): compare, at each end, the largest midline piece within 4 % of the body length of the
    // extreme one (8 mm on the phantom; the next bone inward, a sternum behind a short tail, lies farther).
    double head_mm3 = 0.0, tail_mm3 = 0.0;
    if (front >= 0 && front != back) {
      const double window = 0.04 * ax.body_length_mm;
      for (std::size_t i = 0; i < ncomp; ++i) {
        const std::optional<double> t = midline_position(i);
        if (!t) continue;
        if (*t >= t_front - window) head_mm3 = std::max(head_mm3, comp_mm3[i]);
        if (*t <= t_back + window) tail_mm3 = std::max(tail_mm3, comp_mm3[i]);
      }
    }
    if (front < 0 || front == back) {
      r.warnings.push_back(
          "fewer than two sizeable midline pieces: anterior cannot be told from posterior (taken as the principal "
          "axis)");
      ax.evidence = "no two sizeable midline end pieces";
    } else {
      const double vf = head_mm3, vb = tail_mm3;
      if (vb > vf) ax.anterior = -ax.anterior;
      ax.evidence = fmt::format("largest midline pieces at the ends: {:.0f} mm3 (head end) vs {:.0f} mm3 (tail end)",
                                std::max(vf, vb), std::min(vf, vb));
      if (std::max(vf, vb) < 2.0 * std::min(vf, vb))
        r.warnings.push_back("the midline end pieces differ little in volume (" + ax.evidence +
                             "): anterior may be reversed; pass landmarks (skull, pygostyle) to be sure");
    }
    ax.dorsal = glm::cross(ax.anterior, ax.left);
  }
  for (auto& b : r.bones) b.body = ax.to_body(b.centroid);
  report_progress(progress, "bone separation", 0.7);

  // 4. Gaps between pieces: a multi-source Dijkstra over the grid (26-neighbour steps, mm) out to
  // max_joint_gap_mm; where two pieces' fronts meet, their gap is at most the sum of the two distances
  // and the step between. Adjacent pieces (a split) meet at distance 0 + one step.
  const std::size_t nbones = r.bones.size();
  std::vector<std::vector<double>> gap(nbones, std::vector<double>(nbones, std::numeric_limits<double>::infinity()));
  {
    const float reach = static_cast<float>(o.max_joint_gap_mm);  // each front goes this far: gaps up to 2x are seen
    std::vector<float> dist(mask.voxels.size(), kInfF);
    std::vector<std::uint8_t> owner(mask.voxels.size(), 0);
    using Item = std::pair<float, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
    for (std::size_t v : order) {
      dist[v] = 0;
      owner[v] = r.labels.voxels[v];
      pq.push({0.0f, v});
    }
    while (!pq.empty()) {
      const auto [dv, v] = pq.top();
      pq.pop();
      if (dv > dist[v]) continue;
      const auto at = grid.ijk(v);
      for (int n = 0; n < 26; ++n) {
        if (!grid.inside(at, nb.off[n])) continue;
        const auto w = static_cast<std::size_t>(static_cast<std::int64_t>(v) + nb.step[n]);
        if (owner[w] && owner[w] != owner[v]) {
          double& gg = gap[owner[v] - 1u][owner[w] - 1u];
          gg = std::min(gg, static_cast<double>(dv + nb.mm[n] + dist[w]));
          gap[owner[w] - 1u][owner[v] - 1u] = gg;
          continue;
        }
        const float nd = dv + nb.mm[n];
        if (nd < dist[w] && nd <= reach) {
          dist[w] = nd;
          owner[w] = owner[v];
          pq.push({nd, w});
        }
      }
    }
  }
  report_progress(progress, "bone separation", 0.9);

  // 5. Names.
  std::vector<PieceFeatures> features(nbones);
  for (std::size_t i = 0; i < nbones; ++i) {
    const auto& b = r.bones[i];
    features[i].volume_mm3 = b.volume_mm3;
    features[i].body = b.body;
    features[i].axis_body = {glm::dot(b.main_axis, ax.anterior), glm::dot(b.main_axis, ax.left),
                             glm::dot(b.main_axis, ax.dorsal)};
    features[i].length_mm = b.length_mm;
    if (bone_seed[i] >= 0) features[i].fixed_name = placed_seeds[static_cast<std::size_t>(bone_seed[i])].name;
  }
  // Separate 26-connected pieces lie at least two voxel steps apart; split parts of one piece one step.
  BoneNamingOptions naming_options{o.midline_fraction, o.max_joint_gap_mm, o.cervical_count, unplaced_seeds,
                                   1.9 * min_spacing};
  const BoneNaming naming = name_bone_pieces(features, gap, ax.body_length_mm, naming_options);
  for (std::size_t i = 0; i < nbones; ++i) {
    r.bones[i].name = naming.names[i];
    r.bones[i].reason = naming.reasons[i];
    r.bones[i].from_seed = bone_seed[i] >= 0;
  }
  r.missing.insert(r.missing.end(), naming.missing.begin(), naming.missing.end());

  // 6. Fragments merged into the bone they belong to; labels renumbered without gaps.
  if (std::any_of(naming.part_of.begin(), naming.part_of.end(), [](const std::string& n) { return !n.empty(); })) {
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
    for (auto& b : r.bones) b.body = ax.to_body(b.centroid);
  }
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
