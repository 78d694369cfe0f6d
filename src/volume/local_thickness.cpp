#include "volume/local_thickness.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "volume/crop.h"

namespace ivorybill::volume {

std::string LocalThicknessOptions::validate() const {
  if (!std::isfinite(air_hu) || !std::isfinite(tissue_hu) || tissue_hu <= air_hu)
    return fmt::format("tissue_hu ({} HU) must be finite and above air_hu ({} HU)", tissue_hu, air_hu);
  if (!std::isfinite(window_mm) || window_mm <= 0 || window_mm > 100)
    return fmt::format("window_mm is {} mm; it must lie in (0, 100] mm", window_mm);
  return "";
}

std::array<std::array<int, 3>, 13> thickness_directions() {
  return {{{1, 0, 0},
           {0, 1, 0},
           {0, 0, 1},
           {1, 1, 0},
           {1, -1, 0},
           {1, 0, 1},
           {1, 0, -1},
           {0, 1, 1},
           {0, 1, -1},
           {1, 1, 1},
           {1, 1, -1},
           {1, -1, 1},
           {1, -1, -1}}};
}

namespace {

Image<float> dense(const LocalThickness& t, const LabelMap& mask, bool cross) {
  Image<float> out;
  out.geometry = t.grid;
  out.voxels.assign(mask.voxels.size(), 0.0f);
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (mask.voxels[n]) out.voxels[n] = static_cast<float>(2 * t.window_mm);
  for (const auto& s : t.samples) out.voxels[static_cast<std::size_t>(s.index)] = cross ? s.cross_mm : s.min_mm;
  return out;
}

}  // namespace

Image<float> LocalThickness::min_image(const LabelMap& mask) const { return dense(*this, mask, false); }
Image<float> LocalThickness::cross_image(const LabelMap& mask) const { return dense(*this, mask, true); }

LocalThickness local_thickness(const Volume& hu, const LabelMap& mask, const LocalThicknessOptions& options,
                               const ProgressCallback& progress) {
  if (const std::string why = options.validate(); !why.empty()) throw ConfigError("local thickness: " + why);
  const ImageGeometry& g = hu.geometry;
  const ImageGeometry& m = mask.geometry;
  if (m.spacing != g.spacing || m.direction != g.direction)
    throw InvalidInputError("local thickness: the mask's spacing or direction differs from the volume's");
  const glm::dvec3 first = g.physical_to_index(m.origin);
  for (int a = 0; a < 3; ++a)
    if (std::abs(first[a] - std::round(first[a])) > 1e-3)
      throw InvalidInputError(
          fmt::format("local thickness: the mask's origin is not on a voxel of the volume "
                      "(index {:.4f} along axis {})",
                      first[a], a));
  const IndexBox box = box_in(g, m);
  const std::array<std::int64_t, 3> off = box.lo;

  // Fill fraction per HU value.
  std::vector<float> lut(65536);
  for (int v = -32768; v <= 32767; ++v) {
    const int index = v + 32768;  // widened before it is used as an index
    lut[static_cast<std::size_t>(index)] =
        static_cast<float>(std::clamp((v - options.air_hu) / (options.tissue_hu - options.air_hu), 0.0, 1.0));
  }

  const auto dirs = thickness_directions();
  struct Dir {
    std::array<int, 3> d;
    double step_mm;
    int n;                 // samples each side
    std::int64_t stride;   // linear stride in the volume
    std::int64_t mstride;  // linear stride in the mask
    glm::dvec3 unit;
  };
  std::array<Dir, 13> D;
  const double W = options.window_mm;
  for (int q = 0; q < 13; ++q) {
    const glm::dvec3 v = glm::dvec3(dirs[q][0], dirs[q][1], dirs[q][2]) * g.spacing;
    D[q].d = dirs[q];
    D[q].step_mm = glm::length(v);
    D[q].n = std::max(1, static_cast<int>(std::floor(W / D[q].step_mm)));
    D[q].stride = (dirs[q][2] * g.dims[1] + dirs[q][1]) * g.dims[0] + dirs[q][0];
    D[q].mstride = (dirs[q][2] * m.dims[1] + dirs[q][1]) * m.dims[0] + dirs[q][0];
    D[q].unit = glm::normalize(v);
  }
  // Directions at least 70° from each other (|cos| <= cos 70°): the "cross" set of each direction.
  std::array<std::array<bool, 13>, 13> far{};
  for (int a = 0; a < 13; ++a)
    for (int b = 0; b < 13; ++b)
      far[a][b] = std::abs(glm::dot(D[a].unit, D[b].unit)) <= std::cos(70.0 * M_PI / 180.0) + 1e-9;

  const double fine_step = 0.5 * std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  const int fine_n = static_cast<int>(std::floor(W / fine_step));
  auto f_at = [&](std::int64_t a, std::int64_t b, std::int64_t c) -> float {
    if (a < 0 || b < 0 || c < 0 || a >= g.dims[0] || b >= g.dims[1] || c >= g.dims[2]) return 0.0f;
    return lut[static_cast<std::size_t>(hu.voxels[g.linear_index(a, b, c)] + 32768)];
  };
  auto fill_at = [&](double x, double y, double z) -> double {
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const auto a = static_cast<std::int64_t>(fx), b = static_cast<std::int64_t>(fy), c = static_cast<std::int64_t>(fz);
    const double u = x - fx, v = y - fy, w = z - fz;
    if (a >= 0 && b >= 0 && c >= 0 && a + 1 < g.dims[0] && b + 1 < g.dims[1] && c + 1 < g.dims[2]) {
      const std::size_t n0 = g.linear_index(a, b, c);
      const std::int64_t sj = g.dims[0], sk = g.dims[0] * g.dims[1];
      const std::int16_t* p = hu.voxels.data() + n0;
      auto L = [&](std::int64_t o) { return static_cast<double>(lut[static_cast<std::size_t>(p[o] + 32768)]); };
      const double c00 = L(0) + u * (L(1) - L(0)), c10 = L(sj) + u * (L(sj + 1) - L(sj));
      const double c01 = L(sk) + u * (L(sk + 1) - L(sk)), c11 = L(sk + sj) + u * (L(sk + sj + 1) - L(sk + sj));
      const double c0 = c00 + v * (c10 - c00), c1 = c01 + v * (c11 - c01);
      return c0 + w * (c1 - c0);
    }
    const double c00 = f_at(a, b, c) + u * (f_at(a + 1, b, c) - f_at(a, b, c));
    const double c10 = f_at(a, b + 1, c) + u * (f_at(a + 1, b + 1, c) - f_at(a, b + 1, c));
    const double c01 = f_at(a, b, c + 1) + u * (f_at(a + 1, b, c + 1) - f_at(a, b, c + 1));
    const double c11 = f_at(a, b + 1, c + 1) + u * (f_at(a + 1, b + 1, c + 1) - f_at(a, b + 1, c + 1));
    const double c0 = c00 + v * (c10 - c00), c1 = c01 + v * (c11 - c01);
    return c0 + w * (c1 - c0);
  };
  const std::int64_t ni = m.dims[0], nj = m.dims[1], nk = m.dims[2];
  std::vector<std::vector<ThicknessSample>> per_slice(static_cast<std::size_t>(nk));
  auto inside_mask = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return i >= 0 && j >= 0 && k >= 0 && i < ni && j < nj && k < nk && mask.voxels[m.linear_index(i, j, k)] != 0;
  };
  auto slice_work = [&](std::int64_t k) {
    auto& out = per_slice[static_cast<std::size_t>(k)];
    for (std::int64_t j = 0; j < nj; ++j)
      for (std::int64_t i = 0; i < ni; ++i) {
        const std::size_t mn = m.linear_index(i, j, k);
        if (!mask.voxels[mn]) continue;
        // Near the boundary: a background voxel among the 26 neighbours or the 26 window ends. Deeper
        // voxels are at least a window thick along every direction.
        bool near = false;
        for (int q = 0; q < 13 && !near; ++q)
          for (int s : {-1, 1}) {
            const auto& d = D[q].d;
            if (!inside_mask(i + s * d[0], j + s * d[1], k + s * d[2]) ||
                !inside_mask(i + s * D[q].n * d[0], j + s * D[q].n * d[1], k + s * D[q].n * d[2])) {
              near = true;
              break;
            }
          }
        if (!near) continue;
        const std::int64_t I = i + off[0], J = j + off[1], K = k + off[2];
        std::array<double, 13> sum{};
        for (int q = 0; q < 13; ++q) {
          // Samples every `fine_step` mm along the line, trilinear in the fill fraction: voxel-spaced
          // samples along a body diagonal (2.2 mm apart at the sample spacing) alias a blurred 1 mm sheet.
          const glm::dvec3 step_index = D[q].unit * fine_step / g.spacing;  // index units per sample
          double acc = 0;
          for (int t = -fine_n; t <= fine_n; ++t) {
            const double x = static_cast<double>(I) + t * step_index.x, y = static_cast<double>(J) + t * step_index.y,
                         z = static_cast<double>(K) + t * step_index.z;
            acc += fill_at(x, y, z);
          }
          sum[q] = acc * fine_step;
        }
        int best = 0;
        for (int q = 1; q < 13; ++q)
          if (sum[q] < sum[best]) best = q;
        double cross = 2 * W;
        for (int q = 0; q < 13; ++q)
          if (far[best][q]) cross = std::min(cross, sum[q]);
        ThicknessSample s;
        s.index = static_cast<std::int64_t>(mn);
        s.min_mm = static_cast<float>(std::min(sum[best], 2 * W));
        s.cross_mm = static_cast<float>(std::min(cross, 2 * W));
        s.direction = static_cast<std::uint8_t>(best);
        out.push_back(s);
      }
  };
  const std::int64_t chunk = 16;
  for (std::int64_t k0 = 0; k0 < nk; k0 += chunk) {
    report_progress(progress, "local thickness", static_cast<double>(k0) / static_cast<double>(nk));
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(k0, std::min(nk, k0 + chunk), 1),
                      [&](const tbb::blocked_range<std::int64_t>& r) {
                        for (std::int64_t k = r.begin(); k != r.end(); ++k) slice_work(k);
                      });
  }
  report_progress(progress, "local thickness", 1.0);
  LocalThickness result;
  result.grid = m;
  result.window_mm = W;
  std::size_t total = 0;
  for (const auto& v : per_slice) total += v.size();
  result.samples.reserve(total);
  for (auto& v : per_slice) {
    result.samples.insert(result.samples.end(), v.begin(), v.end());
    std::vector<ThicknessSample>().swap(v);
  }
  return result;
}

}  // namespace ivorybill::volume
