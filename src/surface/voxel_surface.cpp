#include "surface/voxel_surface.h"

#include <algorithm>

#include "surface/isosurface.h"

namespace ivorybill::surface {

TriMesh voxel_set_surface(const ImageGeometry& g, std::array<std::int64_t, 3> lo, std::array<std::int64_t, 3> hi,
                          const std::function<bool(std::int64_t, std::int64_t, std::int64_t, std::size_t)>& inside) {
  for (int a = 0; a < 3; ++a) lo[a] = std::max<std::int64_t>(0, lo[a]), hi[a] = std::min(g.dims[a] - 1, hi[a]);
  if (hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]) return {};
  Volume v;
  v.geometry = g;
  for (int a = 0; a < 3; ++a) v.geometry.dims[a] = hi[a] - lo[a] + 1;
  v.geometry.origin = g.index_to_physical(glm::dvec3(lo[0], lo[1], lo[2]));
  v.voxels.assign(static_cast<std::size_t>(v.geometry.voxel_count()), 0);
  bool any = false;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        if (inside(i, j, k, g.linear_index(i, j, k)))
          v.voxels[v.geometry.linear_index(i - lo[0], j - lo[1], k - lo[2])] = 100, any = true;
  if (!any) return {};
  IsosurfaceOptions io;
  io.isovalue_hu = 50.0;
  return extract_isosurface(v, io);
}

}  // namespace ivorybill::surface
