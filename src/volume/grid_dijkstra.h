// Shortest paths over the voxel grid (Dijkstra, multi-source): the geodesic floods and fronts of bone
// separation and the vertebral column's arc length. The caller owns the distances and says what a step
// costs and what it carries along (a label, an owner); this file owns the queue and the neighbour walk.
#pragma once

#include <cstddef>
#include <functional>
#include <queue>
#include <utility>
#include <vector>

#include "volume/voxel_neighbours.h"

namespace ivorybill::volume {

// Settles voxels in order of dist, starting from `sources` (their dist set by the caller, e.g. 0). For every
// neighbour w (offset number n) of a settled voxel v, relax(v, dist_v, w, n) decides: it returns true when it
// lowered dist[w] (then w is queued at that distance), false to leave w alone. Ties settle in index order.
template <class T, class Relax>
void grid_dijkstra(const VoxelNeighbours& nb, std::vector<T>& dist, const std::vector<std::size_t>& sources,
                   Relax&& relax) {
  using Item = std::pair<T, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (const std::size_t v : sources) queue.push({dist[v], v});
  while (!queue.empty()) {
    // Named copies, not a structured binding: clang 14 (the fuzz build) cannot capture bindings in a lambda.
    const T dv = queue.top().first;
    const std::size_t v = queue.top().second;
    queue.pop();
    if (dv > dist[v]) continue;  // a stale entry: v was settled nearer
    nb.for_each(v, [&](std::size_t w, std::size_t n) {
      if (relax(v, dv, w, n)) queue.push({dist[w], w});
    });
  }
}

}  // namespace ivorybill::volume
