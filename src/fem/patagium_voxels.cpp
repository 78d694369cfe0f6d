#include "fem/patagium_voxels.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/local_thickness.h"

namespace ivorybill::fem {

namespace {

double segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = b - a;
  const double t = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0, 1.0);
  return glm::length(p - (a + t * d));
}

// In-plane distance of p (already in the triangle's plane) to the triangle a b c: 0 inside.
double triangle_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                         const glm::dvec3& n) {
  const bool inside = glm::dot(glm::cross(b - a, p - a), n) >= 0 && glm::dot(glm::cross(c - b, p - b), n) >= 0 &&
                      glm::dot(glm::cross(a - c, p - c), n) >= 0;
  if (inside) return 0.0;
  return std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
}

double quantile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::string PatagiumVoxelOptions::validate() const {
  if (!(max_thickness_mm > 0.0 && max_thickness_mm <= 50.0))
    return fmt::format("max_thickness_mm is {}; it must be in (0, 50] mm", max_thickness_mm);
  if (!(edge_margin_mm >= 0.0 && edge_margin_mm <= 100.0))
    return fmt::format("edge_margin_mm is {}; it must be in [0, 100] mm", edge_margin_mm);
  if (!(plane_reach_mm > 0.0 && plane_reach_mm <= 100.0))
    return fmt::format("plane_reach_mm is {}; it must be in (0, 100] mm", plane_reach_mm);
  if (!(tissue_hu > air_hu)) return fmt::format("tissue_hu {} must be above air_hu {}", tissue_hu, air_hu);
  if (!(min_fill_fraction > 0.0 && min_fill_fraction <= 1.0))
    return fmt::format("min_fill_fraction is {}; it must be in (0, 1]", min_fill_fraction);
  if (!(max_normal_angle_deg >= 30.0 && max_normal_angle_deg <= 90.0))
    return fmt::format(
        "max_normal_angle_deg is {}; it must be in [30, 90] (the sampled directions are up to ~30 deg "
        "apart)",
        max_normal_angle_deg);
  if (min_voxels < 1) return fmt::format("min_voxels is {}; it must be >= 1", min_voxels);
  return "";
}

nlohmann::json PatagiumVoxels::to_json() const {
  return {{"wing", wing},
          {"voxels", voxels.size()},
          {"volume_mm3", volume_mm3},
          {"thickness_mm", {{"median", median_thickness_mm}, {"p05", p05_thickness_mm}, {"p95", p95_thickness_mm}}},
          {"candidates", candidates},
          {"thin_pieces", pieces}};
}

PatagiumVoxels patagium_voxels(const Volume& hu, const LabelMap& skin, const LabelMap& bone, const std::string& wing,
                               const glm::dvec3& s, const glm::dvec3& e, const glm::dvec3& w,
                               const PatagiumVoxelOptions& o, const ProgressCallback& progress) {
  if (const std::string bad = o.validate(); !bad.empty()) throw ConfigError("patagium: " + bad);
  const ImageGeometry& g = hu.geometry;
  // The masks may be crops of the CT's grid (the pipeline keeps them over the specimen's box): same spacing and
  // direction, the origin on one of the CT's voxels.
  const auto placement = [&](const LabelMap& mask, const char* what) {
    if (mask.geometry.spacing != g.spacing || mask.geometry.direction != g.direction)
      throw InvalidInputError(
          fmt::format("patagium: the {} mask is not on the CT's grid (other spacing or axes)", what));
    const volume::IndexBox box = volume::box_in(g, mask.geometry);
    const glm::dvec3 back = g.index_to_physical(glm::dvec3(box.lo[0], box.lo[1], box.lo[2]));
    if (glm::length(back - mask.geometry.origin) > 1e-3 * glm::length(g.spacing))
      throw InvalidInputError(fmt::format("patagium: the {} mask's origin is not on a voxel of the CT", what));
    return box;
  };
  const volume::IndexBox skin_box = placement(skin, "skin"), bone_box = placement(bone, "bone");
  const auto in = [](const LabelMap& mask, const volume::IndexBox& box, std::int64_t i, std::int64_t j,
                     std::int64_t k) {
    if (i < box.lo[0] || j < box.lo[1] || k < box.lo[2] || i >= box.hi[0] || j >= box.hi[1] || k >= box.hi[2])
      return false;
    return mask.at(i - box.lo[0], j - box.lo[1], k - box.lo[2]) != 0;
  };
  const glm::dvec3 normal_raw = glm::cross(e - s, w - s);
  // The smallest angle's sine: a triangle thinner than ~3 degrees has no plane to speak of.
  const double sine = glm::length(normal_raw) /
                      std::max({glm::length(e - s) * glm::length(w - s), glm::length(s - e) * glm::length(w - e),
                                glm::length(s - w) * glm::length(e - w)});
  if (!(sine > 0.05))
    throw InvalidInputError(fmt::format(
        "patagium, {} wing: the shoulder, elbow and wrist centres are collinear (the triangle's sine {:.3f}); the "
        "wing is folded flat or fully straight and spans no patagium",
        wing, sine));
  const glm::dvec3 n = glm::normalize(normal_raw);

  // The voxel box around the triangle grown by the reaches, in the scan's index space.
  const double grow = o.edge_margin_mm + o.plane_reach_mm;
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const glm::dvec3& p : {s, e, w})
    for (int corner = 0; corner < 8; ++corner) {
      const glm::dvec3 q = p + grow * glm::dvec3(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
      const glm::dvec3 ijk = g.physical_to_index(q);
      lo = glm::min(lo, ijk);
      hi = glm::max(hi, ijk);
    }
  std::array<std::int64_t, 3> b0{}, b1{};
  for (int a = 0; a < 3; ++a) {
    b0[static_cast<std::size_t>(a)] =
        std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(lo[a])), 0, g.dims[a] - 1);
    b1[static_cast<std::size_t>(a)] =
        std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(hi[a])), 0, g.dims[a] - 1);
  }
  LabelMap crop;
  crop.geometry = g;
  crop.geometry.origin = g.index_to_physical(glm::dvec3(b0[0], b0[1], b0[2]));
  for (int a = 0; a < 3; ++a) crop.geometry.dims[static_cast<std::size_t>(a)] = b1[a] - b0[a] + 1;
  crop.voxels.assign(static_cast<std::size_t>(crop.geometry.voxel_count()), 0);
  std::vector<std::uint8_t> candidate(crop.voxels.size(), 0);
  PatagiumVoxels out;
  out.wing = wing;
  const ImageGeometry& cg = crop.geometry;
  const double fill_hu = o.air_hu + o.min_fill_fraction * (o.tissue_hu - o.air_hu);
  for (std::int64_t k = 0; k < cg.dims[2]; ++k)
    for (std::int64_t j = 0; j < cg.dims[1]; ++j)
      for (std::int64_t i = 0; i < cg.dims[0]; ++i) {
        const std::int64_t gi = i + b0[0], gj = j + b0[1], gk = k + b0[2];
        const std::size_t full = g.linear_index(gi, gj, gk);
        if (!in(skin, skin_box, gi, gj, gk) && !(hu.voxels[full] > fill_hu)) continue;
        const std::size_t c = cg.linear_index(i, j, k);
        crop.voxels[c] = 1;
        if (in(bone, bone_box, gi, gj, gk)) continue;
        const glm::dvec3 p = cg.index_to_physical(glm::dvec3(i, j, k));
        const double offset = glm::dot(p - s, n);
        if (std::abs(offset) > o.plane_reach_mm) continue;
        if (triangle_distance(p - offset * n, s, e, w, n) > o.edge_margin_mm) continue;
        candidate[c] = 1;
        ++out.candidates;
      }
  report_progress(progress, "patagium voxels", 0.2);

  volume::LocalThicknessOptions lt;
  lt.air_hu = o.air_hu;
  lt.tissue_hu = o.tissue_hu;
  lt.window_mm = std::max(3.0, o.max_thickness_mm);  // thicknesses read up to twice the window
  const volume::LocalThickness thickness = volume::local_thickness(hu, crop, lt);
  // A voxel whose thinnest direction is far from the plane's normal is not across the fold: it gets the
  // window's cap, as a thick voxel.
  const auto directions = volume::thickness_directions();
  std::array<bool, 13> across{};
  for (std::size_t d = 0; d < 13; ++d) {
    const glm::dvec3 step(directions[d][0], directions[d][1], directions[d][2]);
    const glm::dvec3 physical = glm::normalize(g.direction * (g.spacing * step));
    across[d] = std::abs(glm::dot(physical, n)) >= std::cos(o.max_normal_angle_deg * M_PI / 180.0);
  }
  std::vector<float> thick(crop.voxels.size(), static_cast<float>(2.0 * lt.window_mm));
  for (const volume::ThicknessSample& t : thickness.samples)
    if (across[t.direction]) thick[static_cast<std::size_t>(t.index)] = t.min_mm;
  report_progress(progress, "patagium voxels", 0.8);

  // The largest 26-connected piece of the thin candidates.
  LabelMap thin;
  thin.geometry = cg;
  thin.voxels.resize(crop.voxels.size());
  for (std::size_t v = 0; v < crop.voxels.size(); ++v) thin.voxels[v] = candidate[v] && thick[v] < o.max_thickness_mm;
  const volume::RunLabelling labels = volume::label_runs(thin, true, volume::Connectivity::full26);
  const std::vector<std::int64_t> sizes = volume::component_voxel_counts(labels);
  out.pieces = static_cast<std::int64_t>(sizes.size());
  const auto biggest = std::max_element(sizes.begin(), sizes.end());
  const std::int64_t largest_size = biggest == sizes.end() ? 0 : *biggest;
  if (largest_size < o.min_voxels)
    throw InvalidInputError(fmt::format(
        "patagium, {} wing: no skin fold between the shoulder, elbow and wrist: of {} skin voxels over their "
        "triangle (not bone), the largest connected piece thinner than max_thickness_mm {} mm has {} voxels, "
        "fewer than min_voxels {}",
        wing, out.candidates, o.max_thickness_mm, largest_size, o.min_voxels));
  const auto keep = static_cast<std::size_t>(biggest - sizes.begin());
  std::vector<std::uint8_t> wanted(sizes.size(), 0);
  wanted[keep] = 1;
  const std::vector<std::size_t> largest = std::move(volume::component_voxels(labels, wanted)[keep]);
  for (std::size_t c : largest) {
    const std::int64_t i = static_cast<std::int64_t>(c) % cg.dims[0];
    const std::int64_t j = static_cast<std::int64_t>(c) / cg.dims[0] % cg.dims[1];
    const std::int64_t k = static_cast<std::int64_t>(c) / (cg.dims[0] * cg.dims[1]);
    out.voxels.push_back(g.linear_index(i + b0[0], j + b0[1], k + b0[2]));
    out.centres_mm.push_back(cg.index_to_physical(glm::dvec3(i, j, k)));
    out.thickness_mm.push_back(thick[c]);
  }
  out.median_thickness_mm = quantile(out.thickness_mm, 0.5);
  out.p05_thickness_mm = quantile(out.thickness_mm, 0.05);
  out.p95_thickness_mm = quantile(out.thickness_mm, 0.95);
  out.volume_mm3 = static_cast<double>(out.voxels.size()) * g.voxel_volume_mm3();
  report_progress(progress, "patagium voxels", 1.0);
  return out;
}

}  // namespace ivorybill::fem
