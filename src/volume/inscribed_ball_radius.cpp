#include "volume/inscribed_ball_radius.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {

std::vector<float> inscribed_ball_radius_mm(const LabelMap& mask, const std::vector<float>& distance_mm,
                                            double cover_margin_mm) {
  const ImageGeometry& g = mask.geometry;
  if (distance_mm.size() != mask.voxels.size())
    throw InvalidInputError(fmt::format("inscribed ball radius: {} distances for a mask of {} voxels",
                                        distance_mm.size(), mask.voxels.size()));
  const std::int64_t ni = g.dims[0], nj = g.dims[1], nk = g.dims[2];
  std::vector<float> radius(mask.voxels.size(), 0.0f);
  // Largest balls first. A centre already covered by a ball at least as large is skipped: its own ball lies
  // mostly inside that one, and skipping keeps the painting close to linear in the mask's size (the exact
  // maximum would paint every ball).
  std::vector<std::size_t> centres;
  for (std::size_t v = 0; v < mask.voxels.size(); ++v)
    if (mask.voxels[v]) centres.push_back(v);
  std::stable_sort(centres.begin(), centres.end(),
                   [&](std::size_t x, std::size_t y) { return distance_mm[x] > distance_mm[y]; });
  for (const std::size_t v : centres) {
    const float r = distance_mm[v];
    if (radius[v] >= r) continue;
    const auto s = static_cast<std::int64_t>(v);
    const std::int64_t ci = s % ni, cj = (s / ni) % nj, ck = s / (ni * nj);
    const float cover = r + static_cast<float>(cover_margin_mm);
    std::int64_t reach[3];
    for (int a = 0; a < 3; ++a) reach[a] = static_cast<std::int64_t>(std::floor(cover / g.spacing[a]));
    for (std::int64_t dk = -reach[2]; dk <= reach[2]; ++dk)
      for (std::int64_t dj = -reach[1]; dj <= reach[1]; ++dj)
        for (std::int64_t di = -reach[0]; di <= reach[0]; ++di) {
          const std::int64_t i = ci + di, j = cj + dj, k = ck + dk;
          if (i < 0 || j < 0 || k < 0 || i >= ni || j >= nj || k >= nk) continue;
          if (glm::length(glm::dvec3(di, dj, dk) * g.spacing) >= cover) continue;
          const std::size_t q = g.linear_index(i, j, k);
          if (!mask.voxels[q]) continue;
          float& t = radius[q];
          t = std::max(t, r);
        }
  }
  return radius;
}

}  // namespace ivorybill::volume
