#include "surface/isosurface_openvdb.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range3d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "core/error.h"

namespace ivorybill::surface::detail {
namespace {

using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int leaf_dim = static_cast<int>(LeafT::DIM);  // 8

}  // namespace

// The grid stores f = isovalue - HU (negative inside, a level-set-like sign convention, so volumeToMesh
// orients polygons outward) only in leaves whose voxels, or a neighbour one voxel away, see both signs:
// every edge that crosses the isovalue then has both ends in stored leaves. The rest of the volume is
// inactive tiles whose sign signedFloodFill sets from the stored leaves. This is both less memory and faster than
// a dense-to-sparse copy of the whole scan.
TriMesh openvdb_isosurface_index_space(const Volume& field, double isovalue_hu, double adaptivity,
                                       const ProgressCallback& progress) {
  openvdb::initialize();
  const auto& g = field.geometry;
  const std::int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  // Blocks -1 .. n/8: one voxel layer beyond each face of the scan is included (as background), so an
  // object touching the border is closed there, with both ends of the closing edges in stored leaves.
  const std::int64_t bx = nx / leaf_dim + 1, by = ny / leaf_dim + 1, bz = nz / leaf_dim + 1;
  const float iso = static_cast<float>(isovalue_hu);
  // Outside the scan counts as "outside the solid" (an object touching the border gets a closed surface
  // at the border, as flying edges would not): the background is a positive f.
  const float background = 1.0f;

  tbb::enumerable_thread_specific<std::vector<LeafT*>> leaves_per_thread;
  std::atomic<bool> cancelled{false};
  std::atomic<std::int64_t> rows_done{0};
  std::mutex progress_mutex;
  tbb::parallel_for(tbb::blocked_range3d<std::int64_t>(-1, bz, -1, by, -1, bx), [&](const tbb::blocked_range3d<std::int64_t>& r) {
    if (cancelled) return;
    auto& leaves = leaves_per_thread.local();
    for (std::int64_t kb = r.pages().begin(); kb != r.pages().end(); ++kb)
      for (std::int64_t jb = r.rows().begin(); jb != r.rows().end(); ++jb)
        for (std::int64_t ib = r.cols().begin(); ib != r.cols().end(); ++ib) {
          // Voxels of the block widened by one on each side, clamped to the scan.
          const std::int64_t i0 = std::max<std::int64_t>(ib * leaf_dim - 1, 0), i1 = std::min(ib * leaf_dim + leaf_dim + 1, nx);
          const std::int64_t j0 = std::max<std::int64_t>(jb * leaf_dim - 1, 0), j1 = std::min(jb * leaf_dim + leaf_dim + 1, ny);
          const std::int64_t k0 = std::max<std::int64_t>(kb * leaf_dim - 1, 0), k1 = std::min(kb * leaf_dim + leaf_dim + 1, nz);
          bool any_inside = false, any_outside = false;
          // A block on the scan border also borders the (outside) background.
          if (ib <= 0 || jb <= 0 || kb <= 0 || (ib + 1) * leaf_dim >= nx || (jb + 1) * leaf_dim >= ny ||
              (kb + 1) * leaf_dim >= nz)
            any_outside = true;
          for (std::int64_t k = k0; k < k1 && !(any_inside && any_outside); ++k)  // empty beyond the scan
            for (std::int64_t j = j0; j < j1; ++j) {
              const std::int16_t* row = &field.voxels[g.linear_index(0, j, k)];
              for (std::int64_t i = i0; i < i1; ++i) {
                if (iso - static_cast<float>(row[i]) < 0.0f) any_inside = true; else any_outside = true;
              }
            }
          if (!(any_inside && any_outside)) continue;
          const openvdb::Coord origin(static_cast<int>(ib * leaf_dim), static_cast<int>(jb * leaf_dim),
                                      static_cast<int>(kb * leaf_dim));
          auto* leaf = new LeafT(origin, background, true);
          for (int dk = 0; dk < leaf_dim; ++dk)
            for (int dj = 0; dj < leaf_dim; ++dj)
              for (int di = 0; di < leaf_dim; ++di) {
                const std::int64_t i = origin.x() + di, j = origin.y() + dj, k = origin.z() + dk;
                const bool in_scan = i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz;
                // f == 0 (HU exactly at the isovalue) is outside, as in the block test: OpenVDB's inside is f < 0.
                const float f = in_scan ? iso - static_cast<float>(field.at(i, j, k)) : background;
                leaf->setValueOnly(openvdb::Coord(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k)), f);
              }
          leaves.push_back(leaf);
        }
    const std::int64_t done = rows_done += static_cast<std::int64_t>(r.pages().size() * r.rows().size() * r.cols().size());
    if (progress) {
      std::lock_guard lock(progress_mutex);
      if (!cancelled && !progress("isosurface (openvdb): sparse grid", 0.5 * done / double((bx + 1) * (by + 1) * (bz + 1)))) cancelled = true;
    }
  });
  auto grid = openvdb::FloatGrid::create(background);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto& tree = grid->tree();
  for (auto& leaves : leaves_per_thread)
    for (LeafT* leaf : leaves) tree.addLeaf(leaf);  // the tree takes ownership
  if (cancelled) throw CancelledError("cancelled during isosurface (openvdb)");
  if (tree.leafCount() == 0) return {};
  openvdb::tools::signedFloodFill(tree);
  if (progress && !progress("isosurface (openvdb): volumeToMesh", 0.5))
    throw CancelledError("cancelled during isosurface (openvdb)");

  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, 0.0, adaptivity);

  TriMesh mesh;
  mesh.vertices.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) mesh.vertices[i] = {points[i].x(), points[i].y(), points[i].z()};
  mesh.triangles.reserve(triangles.size() + 2 * quads.size());
  // OpenVDB's polygons wind clockwise seen from outside (its normals follow the left-hand rule), hence the
  // reversed order.
  for (const auto& t : triangles)
    mesh.triangles.push_back({static_cast<std::int32_t>(t[0]), static_cast<std::int32_t>(t[2]), static_cast<std::int32_t>(t[1])});
  for (const auto& q : quads) {
    mesh.triangles.push_back({static_cast<std::int32_t>(q[0]), static_cast<std::int32_t>(q[2]), static_cast<std::int32_t>(q[1])});
    mesh.triangles.push_back({static_cast<std::int32_t>(q[0]), static_cast<std::int32_t>(q[3]), static_cast<std::int32_t>(q[2])});
  }
  return mesh;
}

}  // namespace ivorybill::surface::detail
