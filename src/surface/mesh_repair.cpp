// The one translation unit that includes CGAL (it compiles slowly; nothing else needs to).
#include "surface/mesh_repair.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/repair_self_intersections.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <fmt/format.h>

#include "core/error.h"
#include "surface/mesh_metrics.h"

namespace ivorybill::surface {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Polygon = std::vector<std::size_t>;

void to_soup(const TriMesh& mesh, std::vector<Point>& points, std::vector<Polygon>& polygons) {
  points.reserve(mesh.vertices.size());
  for (const auto& p : mesh.vertices) points.emplace_back(p.x, p.y, p.z);
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)  // indices checked by repair_mesh (vertex_index_problem)
    polygons.push_back(
        {static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
}

TriMesh from_mesh(Mesh& m) {
  m.collect_garbage();
  TriMesh out;
  out.vertices.reserve(m.number_of_vertices());
  for (auto v : m.vertices()) {
    const Point& p = m.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  out.triangles.reserve(m.number_of_faces());
  for (auto f : m.faces()) {
    std::array<std::int32_t, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) {
      if (k < 3) t[k] = static_cast<std::int32_t>(static_cast<std::size_t>(v));
      ++k;
    }
    if (k == 3) out.triangles.push_back(t);
  }
  return out;
}

// Welds, drops degenerate and duplicated triangles, orients, splits pinch points; counts into `report`.
Mesh soup_to_mesh(const TriMesh& mesh, RepairReport* report) {
  std::vector<Point> points;
  std::vector<Polygon> polygons;
  to_soup(mesh, points, polygons);
  const std::size_t polygons0 = polygons.size();
  const std::size_t merged = PMP::merge_duplicate_points_in_polygon_soup(points, polygons);
  // A repeated vertex (also one created by welding) makes a triangle degenerate.
  std::size_t removed = 0;
  for (std::size_t i = 0; i < polygons.size();) {
    const Polygon& p = polygons[i];
    if (p[0] == p[1] || p[1] == p[2] || p[0] == p[2]) {
      polygons[i] = polygons.back();
      polygons.pop_back();
      ++removed;
    } else {
      ++i;
    }
  }
  removed += PMP::merge_duplicate_polygons_in_polygon_soup(points, polygons);
  PMP::remove_isolated_points_in_polygon_soup(points, polygons);
  // Orientation flips reverse a polygon in place; compare against the pre-orientation copy to count them.
  const std::vector<Polygon> before = polygons;
  const std::size_t points0 = points.size();
  PMP::orient_polygon_soup(points, polygons);
  std::int64_t flipped = 0;
  for (std::size_t i = 0; i < polygons.size() && i < before.size(); ++i) {
    const Polygon& a = before[i];
    const Polygon& b = polygons[i];
    // Same cyclic order <=> b is a rotation of a. Split vertices change indices, so compare positions.
    auto same = [&](std::size_t x, std::size_t y) { return points[x] == points[y]; };
    bool rotation = false;
    for (int r = 0; r < 3 && !rotation; ++r)
      rotation = same(a[0], b[r]) && same(a[1], b[(r + 1) % 3]) && same(a[2], b[(r + 2) % 3]);
    flipped += !rotation;
  }
  Mesh m;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, m);
  const std::size_t split = PMP::duplicate_non_manifold_vertices(m);
  if (report) {
    report->merged_vertices = static_cast<std::int64_t>(merged);
    report->degenerate_triangles_removed = static_cast<std::int64_t>(removed);
    report->faces_reoriented = flipped;
    report->non_manifold_vertices_split = static_cast<std::int64_t>(points.size() - points0 + split);
  }
  (void)polygons0;
  return m;
}

// Vertices split at a pinch point still coincide, so their fans touch there, which CGAL and TetGen count
// as an intersection. Each copy moves 1 % of the way toward its own one-ring centroid: a gap of a few
// micrometres at a millimetre-sized mesh, and the fans no longer meet.
std::int64_t separate_coincident_vertices(Mesh& m) {
  std::map<Point, std::vector<Mesh::Vertex_index>> at;
  for (auto v : m.vertices()) at[m.point(v)].push_back(v);
  std::int64_t moved = 0;
  for (const auto& [p, vs] : at) {
    if (vs.size() < 2) continue;
    for (auto v : vs) {
      Kernel::Vector_3 sum(0, 0, 0);
      int n = 0;
      for (auto w : CGAL::vertices_around_target(m.halfedge(v), m)) sum = sum + (m.point(w) - CGAL::ORIGIN), ++n;
      if (n == 0) continue;
      const Point c = CGAL::ORIGIN + sum / n;
      m.point(v) = p + 0.01 * (c - p);
      ++moved;
    }
  }
  return moved;
}

std::int64_t self_intersection_pairs(const Mesh& m) {
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(m, std::back_inserter(pairs));
  return static_cast<std::int64_t>(pairs.size());
}

// Total area and the sum of |enclosed volume| over connected components (an inside-out component counts
// like an outward one, so orientation steps do not look like losses). Volume is meaningful once closed.
struct SurfaceMeasure {
  double area = 0.0, volume = 0.0;
  std::int64_t faces = 0;
};

// Adds and removes a temporary property map only; the geometry is not touched.
SurfaceMeasure measure(Mesh& m) {
  SurfaceMeasure s;
  auto map = m.add_property_map<Mesh::Face_index, std::size_t>("f:ivorybill_measure_cc", 0).first;
  const std::size_t nc = PMP::connected_components(m, map);
  std::vector<double> volume(nc, 0.0);
  for (auto f : m.faces()) {
    const auto h = m.halfedge(f);
    const Point& a = m.point(m.target(h));
    const Point& b = m.point(m.target(m.next(h)));
    const Point& d = m.point(m.target(m.next(m.next(h))));
    volume[map[f]] +=
        CGAL::scalar_product(a - CGAL::ORIGIN, CGAL::cross_product(b - CGAL::ORIGIN, d - CGAL::ORIGIN)) / 6.0;
    s.area += std::sqrt(CGAL::cross_product(b - a, d - a).squared_length()) / 2.0;
    ++s.faces;
  }
  m.remove_property_map(map);
  for (double v : volume) s.volume += std::abs(v);
  return s;
}

struct HoleCounts {
  std::int64_t filled = 0, triangles = 0, left_open = 0;
};

HoleCounts fill_all_holes(Mesh& m, std::int64_t max_hole_edges) {
  HoleCounts c;
  std::vector<Mesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(m, std::back_inserter(cycles));
  for (auto h : cycles) {
    if (!m.is_border(h)) continue;  // closed by an earlier fill
    std::int64_t edges = 0;
    for (auto g : CGAL::halfedges_around_face(h, m)) (void)g, ++edges;
    if (max_hole_edges > 0 && edges > max_hole_edges) {
      ++c.left_open;
      continue;
    }
    std::vector<Mesh::Face_index> patch;
    PMP::triangulate_hole(m, h, std::back_inserter(patch));
    if (patch.empty()) {
      ++c.left_open;
    } else {
      ++c.filled;
      c.triangles += static_cast<std::int64_t>(patch.size());
    }
  }
  return c;
}

struct RemovedComponents {
  std::int64_t count = 0;
  double volume = 0.0, area = 0.0;  // sums of |volume| and area of the removed components
};

// Removes components bounding no volume (flat) or less than min_volume.
RemovedComponents remove_small_components(Mesh& m, double min_volume) {
  auto fcc = m.add_property_map<Mesh::Face_index, std::size_t>("f:ivorybill_cc", 0).first;
  const std::size_t nc = PMP::connected_components(m, fcc);
  std::vector<double> volume(nc, 0.0), area(nc, 0.0);
  std::vector<Point> ref(nc);
  std::vector<char> has_ref(nc, 0);
  for (auto f : m.faces()) {
    const std::size_t c = fcc[f];
    const auto h = m.halfedge(f);
    const Point& a = m.point(m.target(h));
    const Point& b = m.point(m.target(m.next(h)));
    const Point& d = m.point(m.target(m.next(m.next(h))));
    if (!has_ref[c]) ref[c] = a, has_ref[c] = 1;
    const Kernel::Vector_3 pa = a - ref[c], pb = b - ref[c], pd = d - ref[c];
    volume[c] += CGAL::scalar_product(pa, CGAL::cross_product(pb, pd)) / 6.0;
    area[c] += std::sqrt(CGAL::cross_product(b - a, d - a).squared_length()) / 2.0;
  }
  std::vector<std::size_t> remove;
  RemovedComponents removed;
  for (std::size_t c = 0; c < nc; ++c)
    if (std::abs(volume[c]) <= 1e-6 * std::pow(area[c], 1.5) || std::abs(volume[c]) < min_volume) {
      remove.push_back(c);
      removed.volume += std::abs(volume[c]);
      removed.area += area[c];
    }
  removed.count = static_cast<std::int64_t>(remove.size());
  if (!remove.empty()) {
    PMP::remove_connected_components(m, remove, fcc);
    m.remove_property_map(fcc);
    m.collect_garbage();
  } else {
    m.remove_property_map(fcc);
  }
  return removed;
}

// Self-intersections are removed group by group: the components that intersect each other (or
// themselves) form a group, and each group is repaired on its own copy, so no group's repair can touch the
// rest of the mesh. Autorefinement is tried first: it keeps the outer boundary of a union (two overlapping
// bones become one). CGAL 5.5 marks it experimental, and its patch classification is made for unions: at a
// local fold inside one body (a decimation artefact) it may keep the fold and drop the body (a 40k-triangle
// skin was reduced to its feather fragments this way; the body's patch is tied by the union-find to a patch
// it marks for removal). So its result is accepted only if the group keeps more than (1 - max_lost_fraction)
// of its area and volume; otherwise, or for what it leaves, CGAL's local remove-and-fill is used, under the
// same condition. A group neither method can repair is kept as it was (and reported as self-intersecting).
struct SelfIntersectionFix {
  std::string method = "none";
  HoleCounts holes;
  std::int64_t groups = 0;                   // groups of mutually intersecting components
  std::int64_t groups_topology_changed = 0;  // local repair cut a handle or split a part off
  std::int64_t components_in = 0, components_out = 0;
};

std::int64_t euler_characteristic(const Mesh& m) {
  return static_cast<std::int64_t>(m.number_of_vertices()) - static_cast<std::int64_t>(m.number_of_edges()) +
         static_cast<std::int64_t>(m.number_of_faces());
}

std::size_t component_count(Mesh& m) {
  auto map = m.add_property_map<Mesh::Face_index, std::size_t>("f:ivorybill_count_cc", 0).first;
  const std::size_t n = PMP::connected_components(m, map);
  m.remove_property_map(map);
  return n;
}

bool keeps_enough(Mesh& before, Mesh& after, double max_lost_fraction) {
  if (!CGAL::is_valid_polygon_mesh(after) || after.number_of_faces() == 0) return false;
  const SurfaceMeasure a = measure(before), b = measure(after);
  const double keep = 1.0 - max_lost_fraction;
  if (CGAL::is_closed(before) && !CGAL::is_closed(after)) return false;
  return b.area >= keep * a.area && (!CGAL::is_closed(before) || b.volume >= keep * a.volume);
}

SelfIntersectionFix fix_self_intersections(Mesh& m, const RepairOptions& options) {
  SelfIntersectionFix fix;
  auto fcc = m.add_property_map<Mesh::Face_index, std::size_t>("f:ivorybill_si_cc", 0).first;
  const std::size_t nc = PMP::connected_components(m, fcc);
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(m, std::back_inserter(pairs));
  // Union-find over components joined by an intersecting face pair.
  std::vector<std::size_t> parent(nc);
  for (std::size_t c = 0; c < nc; ++c) parent[c] = c;
  auto find = [&](std::size_t c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  std::vector<char> involved(nc, 0);
  for (const auto& [f, g] : pairs) {
    involved[fcc[f]] = involved[fcc[g]] = 1;
    parent[find(fcc[f])] = find(fcc[g]);
  }
  std::map<std::size_t, std::vector<std::size_t>> groups;
  std::vector<std::size_t> untouched;
  for (std::size_t c = 0; c < nc; ++c) (involved[c] ? groups[find(c)] : untouched).push_back(c);

  bool used_autorefine = false, used_local = false;
  // Holes are counted only for a result that is kept.
  auto fill = [&](Mesh& g) { return options.fill_holes ? fill_all_holes(g, options.max_hole_edges) : HoleCounts{}; };
  auto count = [&](const HoleCounts& h) {
    fix.holes.filled += h.filled, fix.holes.triangles += h.triangles, fix.holes.left_open += h.left_open;
  };
  Mesh out;
  if (!untouched.empty()) {
    out = m;
    auto out_cc = out.property_map<Mesh::Face_index, std::size_t>("f:ivorybill_si_cc").first;
    PMP::keep_connected_components(out, untouched, out_cc);
    out.remove_property_map(out_cc);
    out.collect_garbage();
  }
  fix.groups = static_cast<std::int64_t>(groups.size());
  for (const auto& entry : groups) {
    const std::vector<std::size_t>& members = entry.second;
    fix.components_in += static_cast<std::int64_t>(members.size());
    Mesh group = m;
    auto group_cc = group.property_map<Mesh::Face_index, std::size_t>("f:ivorybill_si_cc").first;
    PMP::keep_connected_components(group, members, group_cc);
    group.remove_property_map(group_cc);
    group.collect_garbage();
    {
      Mesh refined = group;
      bool fixed = false;
      try {
        // Its return value says whether every intersection was fixed; what is left goes to the local method.
        PMP::experimental::autorefine_and_remove_self_intersections(refined);
        fixed = true;
      } catch (const std::exception&) {
        fixed = false;  // CGAL precondition failures: keep the group as it was
      }
      const HoleCounts h = fixed ? fill(refined) : HoleCounts{};
      if (fixed && keeps_enough(group, refined, options.max_lost_fraction)) {
        count(h);
        group = std::move(refined);
        used_autorefine = true;
      }
    }
    if (self_intersection_pairs(group) > 0) {
      // CGAL's local method removes the faces around the intersections and fills the holes. Preserving the
      // genus (its default) it gives up when the removed region is not a disk: a one-voxel bridge whose four
      // sides cross after smoothing (a twisted tube closing a thin ring of bone, 20 face pairs on the sample
      // skeleton) is an annulus, and no disk around it is free of intersections. Without the genus kept, the
      // bridge is cut and both ends capped. Both are tried; the result with fewer remaining pairs, then the
      // smaller change of |volume|, is kept (a genus-kept patch can also cost much more volume: 2 % of a ring).
      struct Candidate {
        Mesh mesh;
        HoleCounts holes;
        std::int64_t pairs = 0;
        double volume_change = 0.0;
        bool topology_changed = false;
      };
      const SurfaceMeasure group_measure = measure(group);
      const std::int64_t group_euler = euler_characteristic(group);
      std::optional<Candidate> best;
      for (const bool preserve_genus : {true, false}) {
        Candidate c{group, {}, 0, 0.0, false};
        try {
          PMP::experimental::remove_self_intersections(c.mesh, CGAL::parameters::preserve_genus(preserve_genus));
        } catch (const std::exception&) {
          continue;  // CGAL precondition failures: this variant gives nothing
        }
        c.holes = fill(c.mesh);
        if (!keeps_enough(group, c.mesh, options.max_lost_fraction)) continue;
        c.pairs = self_intersection_pairs(c.mesh);
        c.volume_change = std::abs(measure(c.mesh).volume - group_measure.volume);
        c.topology_changed = euler_characteristic(c.mesh) != group_euler;
        if (!best || c.pairs < best->pairs || (c.pairs == best->pairs && c.volume_change < best->volume_change))
          best = std::move(c);
      }
      if (best) {
        count(best->holes);
        fix.groups_topology_changed += best->topology_changed;
        group = std::move(best->mesh);
        used_local = true;
      }
    }
    fix.components_out += static_cast<std::int64_t>(component_count(group));
    out += group;
  }
  m.remove_property_map(fcc);
  out.collect_garbage();
  m = std::move(out);
  if (used_autorefine)
    fix.method = used_local ? "autorefine+remove_and_fill" : "autorefine";
  else if (used_local)
    fix.method = "remove_and_fill";
  return fix;
}

}  // namespace

std::string RepairOptions::validate() const {
  if (max_hole_edges < 0) return fmt::format("max_hole_edges is {}; must be >= 0 (0: no limit)", max_hole_edges);
  if (!(max_lost_fraction > 0.0 && max_lost_fraction <= 1.0))
    return fmt::format("max_lost_fraction is {}; must be in (0, 1]", max_lost_fraction);
  if (!(min_component_volume_mm3 >= 0.0))
    return fmt::format("min_component_volume_mm3 is {}; must be >= 0", min_component_volume_mm3);
  return {};
}

std::string RepairReport::problems() const {
  std::vector<std::string> p;
  if (!closed) p.push_back("not closed (holes left open: " + std::to_string(holes_left_open) + ")");
  if (!manifold) p.push_back("not manifold");
  if (!oriented) p.push_back("not consistently outward oriented");
  if (!self_intersection_free)
    p.push_back(fmt::format("self-intersecting ({} face pairs)", self_intersecting_pairs_after));
  std::string s;
  for (const auto& x : p) s += (s.empty() ? "" : ", ") + x;
  return s;
}

nlohmann::json RepairReport::to_json() const {
  return {{"triangles_before", triangles_before},
          {"vertices_before", vertices_before},
          {"triangles_after", triangles_after},
          {"vertices_after", vertices_after},
          {"merged_vertices", merged_vertices},
          {"degenerate_triangles_removed", degenerate_triangles_removed},
          {"faces_reoriented", faces_reoriented},
          {"non_manifold_vertices_split", non_manifold_vertices_split},
          {"pinch_vertices_separated", pinch_vertices_separated},
          {"borders_stitched", borders_stitched},
          {"holes_filled", holes_filled},
          {"hole_triangles_added", hole_triangles_added},
          {"holes_left_open", holes_left_open},
          {"components_removed", components_removed},
          {"removed_volume_mm3", removed_volume_mm3},
          {"self_intersecting_pairs_before", self_intersecting_pairs_before},
          {"self_intersecting_pairs_after", self_intersecting_pairs_after},
          {"self_intersection_method", self_intersection_method},
          {"self_intersecting_groups", self_intersecting_groups},
          {"components_merged", components_merged},
          {"groups_topology_changed", groups_topology_changed},
          {"components_reversed", components_reversed},
          {"closed", closed},
          {"manifold", manifold},
          {"oriented", oriented},
          {"self_intersection_free", self_intersection_free},
          {"volume_before_mm3", volume_before_mm3},
          {"volume_after_mm3", volume_after_mm3},
          {"seconds", seconds}};
}

RepairResult repair_mesh(const TriMesh& mesh, const RepairOptions& options, const ProgressCallback& progress) {
  if (const std::string problem = options.validate(); !problem.empty()) throw ConfigError("mesh repair: " + problem);
  if (mesh.empty()) throw InvalidInputError("mesh repair: the mesh has no triangles");
  if (const std::string problem = vertex_index_problem(mesh); !problem.empty())
    throw InvalidInputError("mesh repair: " + problem);
  const auto t0 = std::chrono::steady_clock::now();
  RepairReport r;
  r.triangles_before = static_cast<std::int64_t>(mesh.triangle_count());
  r.vertices_before = static_cast<std::int64_t>(mesh.vertex_count());
  r.volume_before_mm3 = mesh_signed_volume_mm3(mesh);
  report_progress(progress, "mesh repair", 0.0);

  // Loss guard: no step may remove more than options.max_lost_fraction of the area, or (between closed
  // meshes) of the enclosed volume, that the step before had, beyond what the small-component rule removed
  // on purpose; nor may the whole repair. A repair that silently returns a fragment of its input is worse
  // than one that refuses.
  const double input_area = mesh_area_mm2(mesh);
  SurfaceMeasure last;
  bool last_closed = false;
  double volume_base = -1.0;                            // |volume| when the mesh was first closed
  double accounted_area = 0.0, accounted_volume = 0.0;  // removed by the small-component rule
  auto guard = [&](const char* step, Mesh& now, double rule_area = 0.0, double rule_volume = 0.0) {
    const SurfaceMeasure s = measure(now);
    const bool closed = CGAL::is_closed(now);
    const double f = options.max_lost_fraction;
    auto lost = [&](const std::string& what, const char* unit, double before, double after, double rule) {
      const double expected = before - rule;
      if (expected > 0.0 && after < (1.0 - f) * expected)
        throw InvalidInputError(fmt::format(
            "mesh repair: step '{}' lost {:.1f} % of the {} ({:.6g} -> {:.6g} {}, of which {:.6g} {} in small "
            "components removed by rule), more than max_lost_fraction = {}; refusing to return a fragment of the input",
            step, 100.0 * (1.0 - after / expected), what, before, after, unit, rule, unit, f));
    };
    lost("area", "mm^2", last.faces > 0 ? last.area : input_area, s.area, rule_area);
    lost("area of the input", "mm^2", input_area, s.area, accounted_area);
    if (last_closed && closed) lost("enclosed volume", "mm^3", last.volume, s.volume, rule_volume);
    if (volume_base >= 0.0 && closed)
      lost("enclosed volume of the first closed mesh", "mm^3", volume_base, s.volume, accounted_volume);
    if (volume_base < 0.0 && closed) volume_base = s.volume, accounted_volume = 0.0;
    last = s, last_closed = closed;
  };

  Mesh m = soup_to_mesh(mesh, &r);
  guard("soup to mesh", m);
  if (r.non_manifold_vertices_split > 0) r.pinch_vertices_separated = separate_coincident_vertices(m);
  r.borders_stitched = static_cast<std::int64_t>(PMP::stitch_borders(m));
  {
    // Zero-area (collinear) triangles: CGAL collapses or flips them away.
    std::int64_t degenerate = 0;
    for (auto f : m.faces()) degenerate += PMP::is_degenerate_triangle_face(f, m);
    if (degenerate > 0) {
      PMP::remove_degenerate_faces(m);
      r.degenerate_triangles_removed += degenerate;
    }
  }
  guard("stitch and degenerate faces", m);
  report_progress(progress, "mesh repair", 0.2);

  if (options.fill_holes) {
    const HoleCounts h = fill_all_holes(m, options.max_hole_edges);
    r.holes_filled += h.filled, r.hole_triangles_added += h.triangles, r.holes_left_open = h.left_open;
    guard("fill holes", m);
  }
  report_progress(progress, "mesh repair", 0.4);

  {
    const RemovedComponents removed = remove_small_components(m, options.min_component_volume_mm3);
    r.components_removed = removed.count, r.removed_volume_mm3 = removed.volume;
    accounted_area += removed.area, accounted_volume += removed.volume;
    if (m.number_of_faces() > 0) guard("remove small components", m, removed.area, removed.volume);
  }
  if (m.number_of_faces() == 0)
    throw InvalidInputError(
        fmt::format("mesh repair: all {} triangles are in components that bound no volume (or "
                    "less than min_component_volume_mm3 = {} mm^3)",
                    r.triangles_before, options.min_component_volume_mm3));

  r.self_intersecting_pairs_before = self_intersection_pairs(m);
  r.self_intersection_method = "none";
  if (r.self_intersecting_pairs_before > 0 && options.remove_self_intersections) {
    const SelfIntersectionFix fix = fix_self_intersections(m, options);
    r.self_intersection_method = fix.method;
    r.holes_filled += fix.holes.filled, r.hole_triangles_added += fix.holes.triangles;
    r.holes_left_open += fix.holes.left_open;
    r.self_intersecting_groups = fix.groups;
    r.groups_topology_changed = fix.groups_topology_changed;
    r.components_merged = std::max<std::int64_t>(0, fix.components_in - fix.components_out);
    guard("remove self-intersections", m);
  }
  report_progress(progress, "mesh repair", 0.8);

  const bool closed_cgal = CGAL::is_closed(m);
  r.self_intersecting_pairs_after = self_intersection_pairs(m);
  if (closed_cgal && r.self_intersecting_pairs_after == 0) {
    // Face normals before and after tell which components were reversed (faces keep their indices).
    std::vector<Kernel::Vector_3> normals;
    for (auto f : m.faces()) normals.push_back(PMP::compute_face_normal(f, m));
    PMP::orient_to_bound_a_volume(m);
    guard("orient to bound a volume", m);
    std::vector<std::size_t> reversed_faces;
    std::size_t i = 0;
    for (auto f : m.faces()) {
      if (normals[i] * PMP::compute_face_normal(f, m) < 0) reversed_faces.push_back(i);
      ++i;
    }
    if (!reversed_faces.empty()) {
      // Count components among the reversed faces.
      auto fcc = m.add_property_map<Mesh::Face_index, std::size_t>("f:cc", 0).first;
      PMP::connected_components(m, fcc);
      std::vector<char> seen(m.number_of_faces() + 1, 0);
      for (std::size_t f : reversed_faces) {
        const std::size_t c = fcc[Mesh::Face_index(static_cast<Mesh::size_type>(f))];
        if (c < seen.size() && !seen[c]) seen[c] = 1, ++r.components_reversed;
      }
      m.remove_property_map(fcc);
    }
  }

  TriMesh out = from_mesh(m);
  const MeshMetrics metrics = compute_mesh_metrics(out);
  r.triangles_after = metrics.triangles;
  r.vertices_after = metrics.vertices;
  r.volume_after_mm3 = metrics.enclosed_volume_mm3;
  r.closed = metrics.closed && closed_cgal;
  r.manifold = metrics.edge_manifold && metrics.vertex_manifold;
  r.oriented = metrics.consistently_oriented && metrics.enclosed_volume_mm3 > 0.0;
  r.self_intersection_free = r.self_intersecting_pairs_after == 0;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report_progress(progress, "mesh repair", 1.0);
  if (options.require_valid && !r.valid())
    throw InvalidInputError(fmt::format("mesh repair of {} triangles could not make a valid animation mesh: {}",
                                        r.triangles_before, r.problems()));
  return {std::move(out), r};
}

std::int64_t count_self_intersections(const TriMesh& mesh) {
  if (mesh.empty()) return 0;
  const Mesh m = soup_to_mesh(mesh, nullptr);
  return self_intersection_pairs(m);
}

}  // namespace ivorybill::surface
