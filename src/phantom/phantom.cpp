// make_phantom: specimen -> truth document -> (re-read truth) -> label maps and CT.
#include "phantom/phantom.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace ivorybill::phantom {

std::string to_string(Preset p) {
  switch (p) {
    case Preset::tiny:
      return "tiny";
    case Preset::sample:
      return "sample";
    case Preset::medium:
      return "medium";
    case Preset::thesis:
      return "thesis";
  }
  return "?";
}

Preset parse_preset(const std::string& s) {
  if (s == "tiny") return Preset::tiny;
  if (s == "sample") return Preset::sample;
  if (s == "medium") return Preset::medium;
  if (s == "thesis") return Preset::thesis;
  throw ConfigError("unknown preset '" + s + "' (allowed: tiny, sample, medium, thesis)");
}

double nominal_hu(Tissue t) {
  switch (t) {
    case Tissue::air:
      return hu_air;
    case Tissue::soft_tissue:
      return hu_soft_tissue;
    case Tissue::bone:
      return hu_bone;
    case Tissue::feather:
      return hu_feather;
    case Tissue::metal:
      return hu_metal;
    case Tissue::patagium:
      return hu_patagium;
  }
  return hu_air;
}

std::string PhantomOptions::validate() const {
  if (!std::isfinite(noise_hu) || noise_hu < 0.0 || noise_hu > 1000.0)
    return "noise_hu must be within 0...1000 HU (got " + std::to_string(noise_hu) + ")";
  if (const std::string why = variation.validate(); !why.empty()) return "variation: " + why;
  return "";
}

ImageGeometry framing_geometry(const Aabb& specimen, double voxel_mm, double slice_ratio) {
  ImageGeometry g;
  g.spacing = glm::dvec3(voxel_mm, voxel_mm, voxel_mm * slice_ratio);
  const glm::dvec3 margin = glm::max(glm::dvec3(6.0), 4.0 * g.spacing);
  const glm::dvec3 lo = specimen.lo - margin, hi = specimen.hi + margin, centre = 0.5 * (lo + hi);
  for (int a = 0; a < 3; ++a) g.dims[a] = static_cast<std::int64_t>(std::ceil((hi[a] - lo[a]) / g.spacing[a])) + 1;
  g.origin = centre - 0.5 * glm::dvec3(g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1) * g.spacing;
  return g;
}

PresetSpec preset_spec(Preset preset, Pose pose) {
  // The thesis scans (thesis ch. 4 [Q]; docs/references.md, "The specimen's scans"): tucked 1024 x 1024 x 515 at 0.26 x
  // 0.26 x 0.518; spread 1024 x 1024 x 273 at 0.264 x 0.264 x 0.989 mm.
  const bool tucked = pose == Pose::tucked;
  const std::array<std::int64_t, 3> thesis_dims = {1024, 1024, tucked ? 515 : 273};
  const glm::dvec3 thesis_spacing = tucked ? glm::dvec3(0.26, 0.26, 0.518) : glm::dvec3(0.264, 0.264, 0.989);
  const glm::dvec3 field = glm::dvec3(thesis_dims[0], thesis_dims[1], thesis_dims[2]) * thesis_spacing;
  PresetSpec s;
  std::array<std::int64_t, 3> dims{};
  switch (preset) {
    case Preset::thesis:
      dims = thesis_dims;
      s.subsamples = 3;
      break;
    case Preset::sample:
      dims = {256, 256, 160};  // the same field as the thesis scan
      break;
    case Preset::medium:
      // Half the thesis resolution along each axis: the middle size of the benchmark's scaling series.
      dims = {thesis_dims[0] / 2, thesis_dims[1] / 2, (thesis_dims[2] + 1) / 2};
      s.subsamples = 3;
      break;
    case Preset::tiny:
      // The same specimen on a coarse grid (1.66 x 1.66 x 2.67 mm): the coarsest at which the label
      // volumes of soft tissue, bone and skin still agree with the truth within 1% (cortical shells are
      // thinner than a voxel, but voxel-centre labels are an unbiased volume estimate), with truth leaves
      // of 0.25 mm so that tiny stays under a second.
      dims = {160, 160, 100};
      s.integration.leaf_mm = 0.25;
      s.integration.levels = 4;
      break;
  }
  s.geometry.dims = dims;
  s.geometry.spacing = field / glm::dvec3(dims[0], dims[1], dims[2]);
  s.geometry.origin = -0.5 * glm::dvec3(dims[0] - 1, dims[1] - 1, dims[2] - 1) * s.geometry.spacing;
  return s;
}

namespace {

nlohmann::json vec_json(const glm::dvec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

// Counter-based normal deviates (splitmix64 + Box-Muller): the value of voxel n depends only on
// (seed, n), so the volume is bit-identical whatever the thread schedule.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
double normal_deviate(std::uint64_t seed, std::uint64_t n) {
  const std::uint64_t a = splitmix64(seed * 0xD1B54A32D192ED03ull + 2 * n);
  const std::uint64_t b = splitmix64(a ^ (2 * n + 1));
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// Lead streaks [E]: in the axial slices (constant k) through the pellet, a radial pattern of bright and
// dark rays, amplitude * cos(rays * theta) * exp(-(rho - r) / decay), cut where it falls below 2 HU.
struct StreakModel {
  double amplitude_hu = 800.0;
  int rays = 6;  // 6 bright and 6 dark rays
  double decay_mm = 12.0;
  double extent_mm(double radius) const { return radius + decay_mm * std::log(amplitude_hu / 2.0); }
};

nlohmann::json specimen_json(const Specimen& sp, const PresetSpec& ps) {
  nlohmann::json j;
  nlohmann::json joints = nlohmann::json::array();
  for (const auto& jt : sp.joints)
    joints.push_back({{"name", jt.name},
                      {"parent", jt.parent < 0 ? nlohmann::json(nullptr) : nlohmann::json(sp.joints[jt.parent].name)},
                      {"centre_mm", vec_json(jt.centre)},
                      {"articulation", jt.articulation}});
  j["joints"] = joints;
  nlohmann::json bones = nlohmann::json::array();
  for (const auto& b : sp.bones) {
    bones.push_back({{"id", b.id},
                     {"name", b.name},
                     {"proximal_joint", sp.joints[b.proximal_joint].name},
                     {"distal_joint",
                      b.distal_joint < 0 ? nlohmann::json(nullptr) : nlohmann::json(sp.joints[b.distal_joint].name)},
                     {"length_mm", b.distal_joint < 0 ? nlohmann::json(nullptr) : nlohmann::json(b.length_mm)},
                     {"hollow", b.cortical_mm > 0.0},
                     {"cortical_thickness_mm", b.cortical_mm},
                     {"cavity", b.cortical_mm <= 0.0 ? "none" : (b.pneumatic ? "air" : "marrow")},
                     {"long_bone", b.long_bone}});
  }
  j["bones"] = bones;
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& p : sp.parts) {
    nlohmann::json pj = {{"name", p.name}, {"role", to_string(p.role)}};
    if (p.role == PartRole::bone) {
      pj["bone_id"] = p.bone_id;
      pj["shell_thickness_mm"] = p.shell_mm;
      pj["cavity"] = p.shell_mm <= 0.0 ? "none" : (p.pneumatic ? "air" : "marrow");
    }
    nlohmann::json prims = nlohmann::json::array();
    for (const auto& q : p.primitives) prims.push_back(to_json(q));
    pj["primitives"] = prims;
    parts.push_back(pj);
  }
  j["parts"] = parts;
  (void)ps;
  return j;
}

}  // namespace

namespace {

using TissueHu = std::array<double, tissue_count>;  // CT value per Tissue

// The specimen in the preset's scan field; a variant with its own voxel size gets a grid framing it (ps.geometry is
// replaced).
Specimen build_phantom_specimen(const PhantomOptions& options, PresetSpec& ps) {
  const ImageGeometry& g = ps.geometry;
  SpecimenOptions so;
  so.pose = options.pose;
  so.feathers = options.feathers;
  so.metal = options.metal;
  so.scale = ps.specimen_scale;
  so.shell_scale = ps.shell_scale;
  so.centre_lps = g.index_to_physical(0.5 * glm::dvec3(g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1));
  so.variation = options.variation;
  Specimen sp = build_specimen(so);
  if (options.variation.voxel_mm) {
    Aabb box;
    for (const Part& part : sp.parts)
      for (const Primitive& q : part.primitives) box.extend(bounds(q));
    ps.geometry = framing_geometry(box, *options.variation.voxel_mm, options.variation.slice_ratio);
  }
  return sp;
}

// CT value of each tissue: the nominal ones, with the variation's bone density.
TissueHu tissue_hu(const PhantomOptions& options) {
  TissueHu hu{};
  for (int t = 0; t < tissue_count; ++t) hu[t] = nominal_hu(static_cast<Tissue>(t));
  hu[static_cast<int>(Tissue::bone)] = options.variation.bone_hu;
  return hu;
}

// The truth document up to the specimen itself: options, scan grid, body axes, joints, bones and parts.
nlohmann::json specimen_truth(const PhantomOptions& options, const PresetSpec& ps, const Specimen& sp) {
  const ImageGeometry& g = ps.geometry;
  nlohmann::json truth;
  truth["format"] = "ivorybill.phantom.truth";
  truth["version"] = 1;
  truth["preset"] = to_string(options.preset);
  truth["pose"] = to_string(options.pose);
  truth["options"] = {{"preset", to_string(options.preset)},
                      {"pose", to_string(options.pose)},
                      {"feathers", options.feathers},
                      {"metal", options.metal},
                      {"seed", options.seed},
                      {"noise_hu", options.noise_hu}};
  truth["variation"] = options.variation.to_json();
  nlohmann::json spaces = nlohmann::json::array();
  for (const JointSpaceTruth& js : sp.joint_spaces)
    spaces.push_back({{"joint", js.joint},
                      {"proximal_bone", js.proximal_bone},
                      {"distal_bone", js.distal_bone},
                      {"gap_mm", js.gap_mm}});
  truth["joint_spaces"] = spaces;
  truth["scan"] = {{"dims", {g.dims[0], g.dims[1], g.dims[2]}},
                   {"spacing_mm", vec_json(g.spacing)},
                   {"origin_mm", vec_json(g.origin)},
                   {"direction", {vec_json(g.direction[0]), vec_json(g.direction[1]), vec_json(g.direction[2])}},
                   {"frame", "LPS"},
                   {"origin_is", "centre of voxel (0, 0, 0)"}};
  truth["axes"] = {{"frame", "LPS"},
                   {"anterior", vec_json(sp.body_to_lps[0])},
                   {"left", vec_json(sp.body_to_lps[1])},
                   {"dorsal", vec_json(sp.body_to_lps[2])},
                   {"specimen_scale", ps.specimen_scale * options.variation.size_scale},
                   {"cortical_thickness_scale", ps.shell_scale}};
  truth.update(specimen_json(sp, ps));
  return truth;
}

// The scan field: from the outer face of the first voxel to that of the last.
Aabb scan_field(const ImageGeometry& g) {
  return Aabb{g.origin - 0.5 * g.spacing, g.origin + (glm::dvec3(g.dims[0], g.dims[1], g.dims[2]) - 0.5) * g.spacing};
}

// truth["volumes"]: the integrated volumes, with the difference to a twice-coarser leaf as their error.
nlohmann::json volumes_json(const TissueVolumes& tv, const SpecimenTruth& st, const Aabb& field, const PresetSpec& ps) {
  nlohmann::json vol;
  const double field_volume = (field.hi.x - field.lo.x) * (field.hi.y - field.lo.y) * (field.hi.z - field.lo.z);
  double non_air = 0.0, non_air_coarse = 0.0;
  for (int t = 1; t < tissue_count; ++t) non_air += tv.tissue[t], non_air_coarse += tv.tissue_coarse[t];
  nlohmann::json labels, errors;
  labels["air"] = field_volume - non_air;
  errors["air"] = std::abs(non_air - non_air_coarse);
  for (int t = 1; t < tissue_count; ++t) {
    labels[to_string(static_cast<Tissue>(t))] = tv.tissue[t];
    errors[to_string(static_cast<Tissue>(t))] = std::abs(tv.tissue[t] - tv.tissue_coarse[t]);
  }
  vol["labels_mm3"] = labels;
  vol["skin_enclosed_mm3"] = tv.skin_enclosed;
  vol["skin_enclosed_tissue_mm3"] = tv.skin_enclosed - tv.tissue[0];
  vol["bone_enclosed_mm3"] = tv.bone_enclosed;
  vol["pneumatic_cavity_mm3"] = tv.tissue[0];
  nlohmann::json per_bone;
  for (const auto& b : st.bones()) per_bone[b.name] = tv.per_bone[b.id];
  vol["bone_enclosed_per_bone_mm3"] = per_bone;
  vol["field_mm3"] = field_volume;
  errors["skin_enclosed"] = std::abs(tv.skin_enclosed - tv.skin_enclosed_coarse);
  errors["bone_enclosed"] = std::abs(tv.bone_enclosed - tv.bone_enclosed_coarse);
  vol["integration"] = {{"method", "adaptive octree over the SDFs, centre label of uniform cells and of leaves"},
                        {"leaf_mm", tv.leaf_mm},
                        {"root_cell_mm", ps.integration.leaf_mm * std::pow(2.0, ps.integration.levels)},
                        {"leaf_cells", tv.leaf_cells},
                        {"estimated_error_mm3", errors},
                        {"error_estimate", "|V(leaf) - V(2 leaf)|"}};
  return vol;
}

// The three volumes on the scan grid, all air.
Phantom blank_phantom(const ImageGeometry& g) {
  Phantom ph;
  ph.ct.geometry = g;
  ph.tissue.geometry = g;
  ph.bones.geometry = g;
  const std::size_t nvox = static_cast<std::size_t>(g.voxel_count());
  ph.ct.voxels.assign(nvox, static_cast<std::int16_t>(hu_air));
  ph.tissue.voxels.assign(nvox, 0);
  ph.bones.voxels.assign(nvox, 0);
  return ph;
}

// Voxels [i0, i1) x [j0, j1) x [k0, k1) of one rasterisation block.
struct VoxelBlock {
  std::int64_t i0, j0, k0, i1, j1, k1;
};

// A block no boundary crosses: every voxel takes the tissue at the block centre, at nominal HU.
void fill_block(const VoxelBlock& b, const PointInfo& info, const ImageGeometry& g, const TissueHu& tissue_hu,
                Phantom& ph) {
  const auto hu = static_cast<std::int16_t>(std::lround(tissue_hu[static_cast<int>(info.tissue)]));
  for (std::int64_t k = b.k0; k < b.k1; ++k)
    for (std::int64_t j = b.j0; j < b.j1; ++j)
      for (std::int64_t i = b.i0; i < b.i1; ++i) {
        const std::size_t n = g.linear_index(i, j, k);
        ph.ct.voxels[n] = hu;
        ph.tissue.voxels[n] = static_cast<std::uint8_t>(info.tissue);
        ph.bones.voxels[n] = info.bone_id;
      }
}

// A block a boundary may cross: each voxel from its centre, with partial volume where a part boundary is
// within half a voxel diagonal. Returns the number of partial-volume voxels.
long long rasterise_block(const VoxelBlock& b, const PartSet& set, const std::vector<int>& cand, const ImageGeometry& g,
                          int ns, const TissueHu& tissue_hu, Phantom& ph) {
  const double r_voxel = 0.5 * glm::length(g.spacing);
  long long partial = 0;
  for (std::int64_t k = b.k0; k < b.k1; ++k)
    for (std::int64_t j = b.j0; j < b.j1; ++j)
      for (std::int64_t i = b.i0; i < b.i1; ++i) {
        const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
        const PointInfo info = set.evaluate(cand, p, r_voxel);
        const std::size_t n = g.linear_index(i, j, k);
        ph.tissue.voxels[n] = static_cast<std::uint8_t>(info.tissue);
        ph.bones.voxels[n] = info.bone_id;
        double hu = tissue_hu[static_cast<int>(info.tissue)];
        if (info.near_surface) {
          // Partial volume: mean HU of ns^3 sub-samples on a regular grid inside the voxel.
          double sum = 0.0;
          for (int c2 = 0; c2 < ns; ++c2)
            for (int b2 = 0; b2 < ns; ++b2)
              for (int a2 = 0; a2 < ns; ++a2) {
                const glm::dvec3 off = (glm::dvec3(a2, b2, c2) + 0.5) / double(ns) - 0.5;
                sum += tissue_hu[static_cast<int>(set.evaluate(cand, p + off * g.spacing).tissue)];
              }
          hu = sum / (ns * ns * ns);
          ++partial;
        }
        ph.ct.voxels[n] = static_cast<std::int16_t>(std::lround(hu));
      }
  return partial;
}

// Rasterise: blocks of 8^3 voxels; parts are culled per block by bounding box and by their distance at the
// block centre, and a block no boundary crosses is filled from its centre. Returns the number of
// partial-volume voxels.
long long rasterise(const PartSet& set, const ImageGeometry& g, int ns, const TissueHu& tissue_hu, Phantom& ph) {
  constexpr int B = 8;
  const std::array<std::int64_t, 3> nb = {(g.dims[0] + B - 1) / B, (g.dims[1] + B - 1) / B, (g.dims[2] + B - 1) / B};
  std::atomic<long long> partial_voxels{0};
  const long long block_count = nb[0] * nb[1] * nb[2];
  tbb::parallel_for(tbb::blocked_range<long long>(0, block_count, 4), [&](const tbb::blocked_range<long long>& range) {
    std::vector<int> near_box, cand;
    long long partial = 0;
    for (long long bi = range.begin(); bi != range.end(); ++bi) {
      const std::int64_t bx = bi % nb[0], by = (bi / nb[0]) % nb[1], bz = bi / (nb[0] * nb[1]);
      const std::int64_t i0 = bx * B, j0 = by * B, k0 = bz * B;
      const VoxelBlock b{
          i0, j0, k0, std::min(i0 + B, g.dims[0]), std::min(j0 + B, g.dims[1]), std::min(k0 + B, g.dims[2])};
      const glm::dvec3 lo = g.index_to_physical(glm::dvec3(b.i0, b.j0, b.k0)) - 0.5 * g.spacing;
      const glm::dvec3 hi = g.index_to_physical(glm::dvec3(b.i1 - 1, b.j1 - 1, b.k1 - 1)) + 0.5 * g.spacing;
      near_box.clear();
      set.overlapping(Aabb{lo, hi}, near_box);
      if (near_box.empty()) continue;
      const glm::dvec3 c = 0.5 * (lo + hi);
      const double r = 0.5 * glm::length(hi - lo);
      cand.clear();
      const bool uniform = set.prune(near_box, c, r, cand);
      if (cand.empty()) continue;
      if (uniform)
        fill_block(b, set.evaluate(cand, c), g, tissue_hu, ph);
      else
        partial += rasterise_block(b, set, cand, g, ns, tissue_hu, ph);
    }
    partial_voxels += partial;
  });
  return partial_voxels.load();
}

// Normalised Gaussian weights for offsets -radius..radius voxels.
std::vector<double> gaussian_kernel(double sigma_voxels, int radius) {
  std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
  double sum = 0.0;
  for (int t = -radius; t <= radius; ++t)
    sum += kernel[t + radius] = std::exp(-0.5 * t * t / (sigma_voxels * sigma_voxels));
  for (auto& w : kernel) w /= sum;
  return kernel;
}

// One pass of the separable blur along `axis`, edges replicated, rounded to int16.
void blur_axis(Volume& ct, const ImageGeometry& g, const std::vector<double>& kernel, int kr, int axis) {
  const std::int64_t n_axis = g.dims[axis];
  const std::int64_t stride = axis == 0 ? 1 : (axis == 1 ? g.dims[0] : g.dims[0] * g.dims[1]);
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  const std::int64_t lines = g.dims[a1] * g.dims[a2];
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, lines, 256), [&](const tbb::blocked_range<std::int64_t>& r) {
    std::vector<double> line(static_cast<std::size_t>(n_axis));
    std::array<std::int64_t, 3> idx{};
    for (std::int64_t l = r.begin(); l != r.end(); ++l) {
      idx[axis] = 0;
      idx[a1] = l % g.dims[a1];
      idx[a2] = l / g.dims[a1];
      const std::size_t base = g.linear_index(idx[0], idx[1], idx[2]);
      std::int16_t mn = ct.voxels[base], mx = mn;
      for (std::int64_t t = 0; t < n_axis; ++t) {
        const std::int16_t v = ct.voxels[base + t * stride];
        line[t] = v;
        mn = std::min(mn, v);
        mx = std::max(mx, v);
      }
      if (mn == mx) continue;  // constant line: the blur changes nothing
      for (std::int64_t t = 0; t < n_axis; ++t) {
        double s = 0.0;
        for (int q = -kr; q <= kr; ++q) s += kernel[q + kr] * line[std::clamp<std::int64_t>(t + q, 0, n_axis - 1)];
        ct.voxels[base + t * stride] = static_cast<std::int16_t>(std::lround(s));
      }
    }
  });
}

// PSF: separable Gaussian, sigma = sigma_voxels voxels along each axis, edges replicated. Each pass rounds
// to int16 (<= 0.5 HU per pass, far below the noise).
void blur(Volume& ct, const ImageGeometry& g, double sigma_voxels) {
  if (!(sigma_voxels > 0.0)) return;
  const int kr = static_cast<int>(std::ceil(3.0 * sigma_voxels));
  const std::vector<double> kernel = gaussian_kernel(sigma_voxels, kr);
  for (int axis = 0; axis < 3; ++axis) blur_axis(ct, g, kernel, kr, axis);
}

// Metal streaks, in the slices through the pellet, outside the pellet. Returns truth["metal"].
nlohmann::json add_metal_streaks(const PelletTruth& pellet, const ImageGeometry& g, Phantom& ph) {
  const StreakModel streak;
  if (!pellet.present) return {{"present", false}};
  const glm::dvec3 pc = pellet.centre;
  const double R = pellet.radius_mm, ext = streak.extent_mm(R);
  const glm::dvec3 ic = g.physical_to_index(pc);
  const auto k_lo = static_cast<std::int64_t>(std::ceil(ic.z - R / g.spacing.z));
  const auto k_hi = static_cast<std::int64_t>(std::floor(ic.z + R / g.spacing.z));
  for (std::int64_t k = std::max<std::int64_t>(k_lo, 0); k <= std::min(k_hi, g.dims[2] - 1); ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
        const double dx = p.x - pc.x, dy = p.y - pc.y, rho = std::hypot(dx, dy);
        if (rho <= R || rho > ext) continue;
        const std::size_t n = g.linear_index(i, j, k);
        if (ph.tissue.voxels[n] == static_cast<std::uint8_t>(Tissue::metal)) continue;
        const double delta =
            streak.amplitude_hu * std::cos(streak.rays * std::atan2(dy, dx)) * std::exp(-(rho - R) / streak.decay_mm);
        ph.ct.voxels[n] =
            static_cast<std::int16_t>(std::clamp<long>(std::lround(ph.ct.voxels[n] + delta), -32768, 32767));
      }
  return {{"present", true},
          {"centre_mm", vec_json(pc)},
          {"radius_mm", R},
          {"hu", hu_metal},
          {"label", "metal (the pellet only; streaks are not labelled)"},
          {"streaks",
           {{"model",
             "amplitude_hu * cos(rays * theta) * exp(-(rho - radius_mm) / decay_mm), radius_mm < rho <= extent_mm"},
            {"amplitude_hu", streak.amplitude_hu},
            {"rays", streak.rays},
            {"decay_mm", streak.decay_mm},
            {"extent_mm", ext},
            {"slices_k", {std::max<std::int64_t>(k_lo, 0), std::min(k_hi, g.dims[2] - 1)}},
            {"applied", "after the PSF blur, before the noise"}}}};
}

// Noise, rounding and clamping to the CT range.
void add_noise(Volume& ct, double noise_hu, std::uint64_t seed) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ct.voxels.size(), 1 << 16),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t n = r.begin(); n != r.end(); ++n) {
                        const double v = ct.voxels[n] + noise_hu * normal_deviate(seed, n);
                        ct.voxels[n] = static_cast<std::int16_t>(std::clamp<long>(std::lround(v), hu_min, hu_max));
                      }
                    });
}

nlohmann::json feathers_json(const PhantomOptions& options, const Specimen& sp) {
  nlohmann::json feathers = {{"present", options.feathers}};
  if (!options.feathers) return feathers;
  nlohmann::json list = nlohmann::json::array();
  for (const auto& f : sp.feathers)
    list.push_back({{"name", f.name},
                    {"kind", f.kind},
                    {"index", f.index},
                    {"bone", f.bone},
                    {"root_mm", vec_json(f.root)},
                    {"tip_mm", vec_json(f.tip)},
                    {"length_mm", f.length_mm},
                    {"vane_width_mm", f.vane_width_mm},
                    {"vane_thickness_mm", f.vane_thickness_mm}});
  feathers["list"] = list;
  feathers["hu"] = hu_feather;
  feathers["remiges_per_wing"] = 21;
  feathers["rectrices"] = 12;
  return feathers;
}

// The label values and rules and how the CT was rendered from the labels.
void add_rendering_truth(const PhantomOptions& options, const PresetSpec& ps, long long partial_voxels,
                         nlohmann::json& truth) {
  truth["labels"] = {{"air", 0}, {"soft_tissue", 1}, {"bone", 2}, {"feather", 3}, {"metal", 4}, {"patagium", 5}};
  truth["label_rule"] =
      "tissue of the voxel centre; priority metal > bone > pneumatic cavity (air) > soft tissue > patagium > feather > "
      "air";
  truth["bones_map_rule"] =
      "id of the bone whose outer surface encloses the voxel centre (cortex and cavity), deepest where bones overlap, "
      "0 = none";
  truth["rendering"] = {{"hu_per_tissue",
                         {{"air", hu_air},
                          {"soft_tissue", hu_soft_tissue},
                          {"bone", options.variation.bone_hu},
                          {"feather", hu_feather},
                          {"metal", hu_metal},
                          {"patagium", hu_patagium}}},
                        {"partial_volume",
                         {{"subsamples_per_axis", ps.subsamples},
                          {"applied_where", "a part boundary lies within half a voxel diagonal of the voxel centre"},
                          {"voxels", partial_voxels}}},
                        {"psf_sigma_mm", vec_json(ps.psf_sigma_voxels * ps.geometry.spacing)},
                        {"noise_hu", options.noise_hu},
                        {"noise", "Gaussian, counter-based (splitmix64 + Box-Muller) on (seed, voxel index)"},
                        {"seed", options.seed},
                        {"clamp_hu", {hu_min, hu_max}},
                        {"order", "partial-volume HU -> PSF blur -> metal streaks -> noise -> round -> clamp"}};
}

}  // namespace

Phantom make_phantom(const PhantomOptions& options, const ProgressCallback& progress) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("phantom options: " + e);
  PresetSpec ps = preset_spec(options.preset, options.pose);
  const Specimen sp = build_phantom_specimen(options, ps);
  const ImageGeometry& g = ps.geometry;
  nlohmann::json truth = specimen_truth(options, ps, sp);

  // From here on everything is computed from the truth document, as a reader of truth.json would.
  const SpecimenTruth st = SpecimenTruth::from_json(truth);
  const PartSet& set = st.parts();
  const Aabb field = scan_field(g);
  if (!field.contains(set.bounds()))
    throw Error("phantom: the specimen does not fit the scan field of preset " + to_string(options.preset));

  report_progress(progress, "truth volumes", 0.0);
  const TissueVolumes tv = integrate_volumes(set, st.max_bone_id(), ps.integration, sub_progress(progress, 0.0, 0.3));
  truth["volumes"] = volumes_json(tv, st, field, ps);

  Phantom ph = blank_phantom(g);
  const TissueHu hu = tissue_hu(options);
  const long long partial_voxels = rasterise(set, g, ps.subsamples, hu, ph);
  report_progress(progress, "rasterised", 0.6);
  blur(ph.ct, g, ps.psf_sigma_voxels);
  report_progress(progress, "blurred", 0.75);
  truth["metal"] = add_metal_streaks(sp.pellet, g, ph);
  add_noise(ph.ct, options.noise_hu, options.seed);

  truth["feathers"] = feathers_json(options, sp);
  add_rendering_truth(options, ps, partial_voxels, truth);
  ph.truth = std::move(truth);
  report_progress(progress, "done", 1.0);
  return ph;
}

}  // namespace ivorybill::phantom
