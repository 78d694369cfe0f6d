#include "volume/metal.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/crop.h"
#include "volume/voxel_neighbours.h"

namespace ivorybill::volume {

std::string MetalOptions::validate() const {
  if (!std::isfinite(metal_hu) || metal_hu <= 1000 || metal_hu > 32767)
    return fmt::format("metal_hu is {} HU; it must lie in (1000, 32767] HU (above bone, about +1000 HU)", metal_hu);
  if (!std::isfinite(centre_level_hu) || centre_level_hu >= metal_hu)
    return fmt::format("centre_level_hu is {} HU; it must lie below metal_hu ({} HU)", centre_level_hu, metal_hu);
  if (!std::isfinite(streak_radius_mm) || streak_radius_mm < 0 || streak_radius_mm > 500)
    return fmt::format("streak_radius_mm is {} mm; it must lie in [0, 500] mm", streak_radius_mm);
  if (!std::isfinite(halo_mm) || halo_mm < 0 || halo_mm > 100)
    return fmt::format("halo_mm is {} mm; it must lie in [0, 100] mm", halo_mm);
  return "";
}

nlohmann::json MetalPiece::to_json() const {
  return {{"centre_mm", {centre_mm.x, centre_mm.y, centre_mm.z}},  {"volume_mm3", volume_mm3},
          {"equivalent_radius_mm", equivalent_radius_mm},          {"voxels", voxels},
          {"bbox_voxels", {{"min", bbox_min}, {"max", bbox_max}}}, {"max_hu", max_hu}};
}

nlohmann::json MetalDetection::to_json() const {
  nlohmann::json p = nlohmann::json::array();
  for (const auto& x : pieces) p.push_back(x.to_json());
  return {{"pieces", p},
          {"count", pieces.size()},
          {"region_voxels", region_voxels},
          {"region_dims", region.geometry.dims},
          {"region_origin_mm", {region.geometry.origin.x, region.geometry.origin.y, region.geometry.origin.z}}};
}

MetalDetection detect_metal(const Volume& hu, const MetalOptions& options, const ProgressCallback& progress) {
  if (const std::string why = options.validate(); !why.empty()) throw ConfigError("metal: " + why);
  const ImageGeometry& g = hu.geometry;
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  // Metal voxels are few: collect their indices per slice, then group them.
  std::vector<std::vector<std::int64_t>> per_slice(static_cast<std::size_t>(nk));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nk), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k) {
      const std::int16_t* p = hu.voxels.data() + g.linear_index(0, 0, k);
      for (std::int64_t n = 0; n < ni * nj; ++n)
        if (p[n] >= options.metal_hu) per_slice[static_cast<std::size_t>(k)].push_back(k * ni * nj + n);
    }
  });
  report_progress(progress, "metal: grouping", 0.5);
  std::vector<std::int64_t> metal;
  for (const auto& v : per_slice) metal.insert(metal.end(), v.begin(), v.end());
  std::unordered_map<std::int64_t, int> piece_of;
  for (auto n : metal) piece_of[n] = -1;
  MetalDetection out;
  // Metal voxels are a sparse set: grouped by a flood over a hash map of them rather than a full-volume
  // labelling (label_runs), which would need a mask of the whole scan for a few hundred voxels.
  std::vector<std::vector<std::int64_t>> members;
  const VoxelNeighbours nb(g, Connectivity::full26);
  for (auto start : metal) {
    if (piece_of[start] >= 0) continue;
    const int id = static_cast<int>(members.size());
    members.emplace_back();
    std::vector<std::int64_t> stack{start};
    piece_of[start] = id;
    while (!stack.empty()) {
      const std::int64_t n = stack.back();
      stack.pop_back();
      members[id].push_back(n);
      nb.for_each(static_cast<std::size_t>(n), [&](std::size_t q, std::size_t) {
        auto it = piece_of.find(static_cast<std::int64_t>(q));
        if (it == piece_of.end() || it->second >= 0) return;
        it->second = id;
        stack.push_back(it->first);
      });
    }
  }
  const double voxel_mm3 = g.voxel_volume_mm3();
  for (const auto& mem : members) {
    MetalPiece p;
    p.voxels = static_cast<std::int64_t>(mem.size());
    p.bbox_min = {ni, nj, nk};
    p.bbox_max = {-1, -1, -1};
    for (auto n : mem) {
      const std::array<std::int64_t, 3> ijk{n % ni, (n / ni) % nj, n / (ni * nj)};
      for (int a = 0; a < 3; ++a) {
        p.bbox_min[a] = std::min(p.bbox_min[a], ijk[a]);
        p.bbox_max[a] = std::max(p.bbox_max[a], ijk[a]);
      }
      p.max_hu = std::max(p.max_hu, static_cast<double>(hu.voxels[static_cast<std::size_t>(n)]));
    }
    // Centre: HU above centre_level_hu over the box grown by 2 voxels (the partial-volume rim of the piece
    // counts; bone and bone plus a bright streak stay below the level).
    glm::dvec3 sum(0.0);
    double wsum = 0;
    for (std::int64_t k = std::max<std::int64_t>(0, p.bbox_min[2] - 2); k <= std::min(nk - 1, p.bbox_max[2] + 2); ++k)
      for (std::int64_t j = std::max<std::int64_t>(0, p.bbox_min[1] - 2); j <= std::min(nj - 1, p.bbox_max[1] + 2); ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, p.bbox_min[0] - 2); i <= std::min(ni - 1, p.bbox_max[0] + 2);
             ++i) {
          const double w = hu.voxels[g.linear_index(i, j, k)] - options.centre_level_hu;
          if (w <= 0) continue;
          sum += w * glm::dvec3(i, j, k);
          wsum += w;
        }
    p.centre_mm = g.index_to_physical(sum / wsum);
    // Volume: voxels at or above the half level between soft tissue and the piece's peak (the 50% partial-
    // volume iso-level), within one voxel of the piece's box.
    const double half = 0.5 * (options.tissue_hu + p.max_hu);
    std::int64_t at_half = 0;
    for (std::int64_t k = std::max<std::int64_t>(0, p.bbox_min[2] - 1); k <= std::min(nk - 1, p.bbox_max[2] + 1); ++k)
      for (std::int64_t j = std::max<std::int64_t>(0, p.bbox_min[1] - 1); j <= std::min(nj - 1, p.bbox_max[1] + 1); ++j)
        for (std::int64_t i = std::max<std::int64_t>(0, p.bbox_min[0] - 1); i <= std::min(ni - 1, p.bbox_max[0] + 1);
             ++i)
          at_half += hu.voxels[g.linear_index(i, j, k)] >= half;
    p.volume_mm3 = static_cast<double>(at_half) * voxel_mm3;
    p.equivalent_radius_mm = std::cbrt(3 * p.volume_mm3 / (4 * M_PI));
    out.pieces.push_back(p);
  }
  std::sort(out.pieces.begin(), out.pieces.end(),
            [](const MetalPiece& a, const MetalPiece& b) { return a.voxels > b.voxels; });

  // The region: union over pieces of (halo sphere) ∪ (streak disc in the piece's slices).
  out.region.geometry = g;
  out.region.geometry.dims = {1, 1, 1};
  out.region.voxels.assign(1, 0);
  if (out.pieces.empty()) return out;
  IndexBox box{{ni, nj, nk}, {0, 0, 0}};
  for (const auto& p : out.pieces) {
    const glm::dvec3 c = g.physical_to_index(p.centre_mm);
    const double rin = p.equivalent_radius_mm + std::max(options.streak_radius_mm, options.halo_mm);
    const double rz = p.equivalent_radius_mm + options.halo_mm;
    const glm::dvec3 reach(rin / g.spacing.x, rin / g.spacing.y, rz / g.spacing.z);
    for (int a = 0; a < 3; ++a) {
      const std::int64_t lo = std::min(p.bbox_min[a], static_cast<std::int64_t>(std::floor(c[a] - reach[a])));
      const std::int64_t hi = std::max(p.bbox_max[a], static_cast<std::int64_t>(std::ceil(c[a] + reach[a])));
      box.lo[a] = std::clamp<std::int64_t>(std::min(box.lo[a], lo), 0, g.dims[a]);
      box.hi[a] = std::clamp<std::int64_t>(std::max(box.hi[a], hi + 1), 0, g.dims[a]);
    }
  }
  LabelMap region;
  region.geometry = g;
  region.geometry.dims = {box.hi[0] - box.lo[0], box.hi[1] - box.lo[1], box.hi[2] - box.lo[2]};
  region.geometry.origin = g.index_to_physical(glm::dvec3(box.lo[0], box.lo[1], box.lo[2]));
  region.voxels.assign(static_cast<std::size_t>(region.geometry.voxel_count()), 0);
  const auto& rg = region.geometry;
  for (const auto& p : out.pieces) {
    const double r_halo = p.equivalent_radius_mm + options.halo_mm;
    const double r_streak = p.equivalent_radius_mm + options.streak_radius_mm;
    for (std::int64_t k = 0; k < rg.dims[2]; ++k)
      for (std::int64_t j = 0; j < rg.dims[1]; ++j)
        for (std::int64_t i = 0; i < rg.dims[0]; ++i) {
          const glm::dvec3 q = rg.index_to_physical(glm::dvec3(i, j, k));
          const glm::dvec3 d = q - p.centre_mm;
          // The slices through the piece: its voxels' slices, and every slice within its radius plus half
          // a slice (pole slices cut the piece too thinly to reach metal_hu but carry its streaks).
          const std::int64_t K = k + box.lo[2];
          const bool in_slices = (K >= p.bbox_min[2] && K <= p.bbox_max[2]) ||
                                 std::abs(d.z) <= p.equivalent_radius_mm + 0.5 * g.spacing.z + 0.5;
          if (glm::length(d) <= r_halo || (in_slices && std::hypot(d.x, d.y) <= r_streak))
            region.at(i, j, k) = std::max<std::uint8_t>(region.at(i, j, k), 2);
        }
  }
  for (const auto& v : per_slice)
    for (auto n : v) {
      const std::int64_t i = n % ni - box.lo[0], j = (n / ni) % nj - box.lo[1], k = n / (ni * nj) - box.lo[2];
      region.at(i, j, k) = 1;
    }
  for (auto v : region.voxels) out.region_voxels += v != 0;
  out.region = std::move(region);
  report_progress(progress, "metal", 1.0);
  return out;
}

std::int64_t rethreshold_across_region(LabelMap& mask, const Volume& hu, double threshold_hu, const LabelMap& region) {
  const ImageGeometry& g = hu.geometry;
  for (const LabelMap* m : {static_cast<const LabelMap*>(&mask), &region})
    if (m->geometry.spacing != g.spacing || m->geometry.direction != g.direction)
      throw InvalidInputError("metal region: the mask's or region's spacing or direction differs from the volume's");
  const IndexBox mb = box_in(g, mask.geometry), rb = box_in(g, region.geometry);
  const auto& rd = region.geometry.dims;
  std::int64_t changed = 0;
  for (std::int64_t j = 0; j < rd[1]; ++j)
    for (std::int64_t i = 0; i < rd[0]; ++i) {
      const std::int64_t I = i + rb.lo[0], J = j + rb.lo[1];
      if (I < 0 || J < 0 || I >= g.dims[0] || J >= g.dims[1]) continue;
      std::int64_t k = 0;
      while (k < rd[2]) {
        if (!region.at(i, j, k)) {
          ++k;
          continue;
        }
        std::int64_t k1 = k;
        while (k1 + 1 < rd[2] && region.at(i, j, k1 + 1)) ++k1;
        const std::int64_t below = k + rb.lo[2] - 1, above = k1 + rb.lo[2] + 1;
        const bool has_below = below >= 0, has_above = above < g.dims[2];
        for (std::int64_t kk = k; kk <= k1; ++kk) {
          const std::int64_t K = kk + rb.lo[2];
          double v;
          if (has_below && has_above) {
            const double t = static_cast<double>(K - below) / static_cast<double>(above - below);
            v = (1 - t) * hu.at(I, J, below) + t * hu.at(I, J, above);
          } else if (has_below) {
            v = hu.at(I, J, below);
          } else if (has_above) {
            v = hu.at(I, J, above);
          } else {
            continue;
          }
          const std::int64_t mi = I - mb.lo[0], mj = J - mb.lo[1], mk = K - mb.lo[2];
          if (mi < 0 || mj < 0 || mk < 0 || mi >= mask.geometry.dims[0] || mj >= mask.geometry.dims[1] ||
              mk >= mask.geometry.dims[2])
            continue;
          std::uint8_t& out = mask.at(mi, mj, mk);
          const std::uint8_t want = v >= threshold_hu ? 1 : 0;
          if ((out != 0) != (want != 0)) ++changed;
          out = want;
        }
        k = k1 + 1;
      }
    }
  return changed;
}

}  // namespace ivorybill::volume
