#include "surface/contour_caps.h"

#include <list>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

namespace ivorybill::surface::detail {
namespace {

struct VertexInfo {
  std::int32_t id = 0;
  bool ours = false;  // false: a vertex CGAL added (crossing constraints)
};
struct FaceInfo {
  int nesting = -1;  // constrained edges crossed from the infinite face; odd = inside the polygon
};
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, Kernel>;
using Fb = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Kernel, CGAL::Constrained_triangulation_face_base_2<Kernel>>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::Exact_predicates_tag>;

// Flood fill from `start` without crossing constraints; constrained edges met are queued for the next level.
void mark(const Cdt& cdt, Cdt::Face_handle start, int level, std::list<Cdt::Edge>& border) {
  if (start->info().nesting != -1) return;
  std::list<Cdt::Face_handle> queue{start};
  while (!queue.empty()) {
    Cdt::Face_handle f = queue.front();
    queue.pop_front();
    if (f->info().nesting != -1) continue;
    f->info().nesting = level;
    for (int i = 0; i < 3; ++i) {
      Cdt::Face_handle n = f->neighbor(i);
      if (n->info().nesting != -1) continue;
      if (cdt.is_constrained(Cdt::Edge(f, i)))
        border.emplace_back(f, i);
      else
        queue.push_back(n);
    }
  }
}

}  // namespace

std::vector<std::array<std::int32_t, 3>> triangulate_polygon_with_holes(const std::vector<std::vector<glm::dvec2>>& rings,
                                                                        const std::vector<std::vector<std::int32_t>>& ids) {
  Cdt cdt;
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const auto& ring = rings[r];
    std::vector<Cdt::Vertex_handle> vh;
    vh.reserve(ring.size());
    for (std::size_t p = 0; p < ring.size(); ++p) {
      vh.push_back(cdt.insert(Cdt::Point(ring[p].x, ring[p].y)));
      vh.back()->info() = {ids[r][p], true};
    }
    for (std::size_t p = 0; p < vh.size(); ++p)
      if (vh[p] != vh[(p + 1) % vh.size()]) cdt.insert_constraint(vh[p], vh[(p + 1) % vh.size()]);
  }
  std::list<Cdt::Edge> border;
  mark(cdt, cdt.infinite_face(), 0, border);
  while (!border.empty()) {
    const Cdt::Edge e = border.front();
    border.pop_front();
    Cdt::Face_handle n = e.first->neighbor(e.second);
    if (n->info().nesting == -1) mark(cdt, n, e.first->info().nesting + 1, border);
  }
  std::vector<std::array<std::int32_t, 3>> out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().nesting % 2 != 1) continue;
    if (!f->vertex(0)->info().ours || !f->vertex(1)->info().ours || !f->vertex(2)->info().ours) continue;
    out.push_back({f->vertex(0)->info().id, f->vertex(1)->info().id, f->vertex(2)->info().id});
  }
  return out;
}

}  // namespace ivorybill::surface::detail
