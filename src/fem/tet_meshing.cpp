#include "fem/tet_meshing.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <map>
#include <new>
#include <numbers>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "fem/forked_child.h"
#include "fem/tetgen_check.h"
#include "fem/tetgen_surface.h"

namespace ivorybill::fem {
namespace {

constexpr int kHistogramBins = 18;   // 10-degree bins over [0, 180]
constexpr int kRadiusEdgeBins = 19;  // 0.25-wide bins from 0.5, the last open-ended
constexpr double kRadiusEdgeFirst = 0.5, kRadiusEdgeBin = 0.25;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// TetGen 1.5's exit codes (tetgen.h terminatetetgen), said as what is wrong with the surface.
std::string tetgen_failure(int code) {
  switch (code) {
    case 2:
      return "TetGen hit an internal error (error 2), which nearly coincident or nearly touching surface triangles "
             "usually cause";
    case 3:
      return "the surface intersects itself (TetGen error 3): two of its triangles cross or overlap; "
             "fem::tetgen_check lists them";
    case 4:
      return "the surface has a feature too small for TetGen's tolerance (error 4): a tiny edge or a sliver "
             "triangle relative to the surface's size";
    case 5:
      return "two facets of the surface are very close to each other (TetGen error 5); the -Y option (no points "
             "added on the boundary) may get through";
    case 10:
      return "TetGen found the input invalid (error 10), e.g. duplicated vertices or degenerate triangles";
    default:
      return fmt::format("TetGen failed with error {}", code);
  }
}

// The closedness TetGen needs for a volume: every undirected edge in exactly two triangles.
void check_surface(const TriMesh& s) {
  if (s.empty()) throw InvalidInputError("tetrahedralize_surface: the surface has no triangles");
  if (const std::string problem = vertex_index_problem(s); !problem.empty())
    throw InvalidInputError("tetrahedralize_surface: " + problem);
  for (std::size_t v = 0; v < s.vertices.size(); ++v)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(s.vertices[v][k]))
        throw InvalidInputError(fmt::format("tetrahedralize_surface: vertex {} has a non-finite coordinate", v));
  std::map<std::pair<std::int32_t, std::int32_t>, int> edge_uses;
  for (std::size_t f = 0; f < s.triangles.size(); ++f) {
    const auto& t = s.triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
      throw InvalidInputError(
          fmt::format("tetrahedralize_surface: triangle {} repeats a vertex ({}, {}, {})", f, t[0], t[1], t[2]));
    for (int k = 0; k < 3; ++k) ++edge_uses[std::minmax(t[k], t[(k + 1) % 3])];
  }
  std::size_t bad = 0;
  std::pair<std::int32_t, std::int32_t> first{};
  int first_uses = 0;
  for (const auto& [edge, uses] : edge_uses)
    if (uses != 2) {
      if (bad++ == 0) first = edge, first_uses = uses;
    }
  if (bad > 0)
    throw InvalidInputError(fmt::format(
        "tetrahedralize_surface: the surface is not closed: {} of its {} edges are not shared by exactly two "
        "triangles (edge {}-{} is in {}); close or repair it first",
        bad, edge_uses.size(), first.first, first.second, first_uses));
}

// The winding number of the surface around p: the triangles' solid angles (Van Oosterom & Strackee's formula)
// over 4 pi; ~1 inside a closed outward surface, ~0 outside, whichever way the triangles turn in sign.
double winding_number(const TriMesh& s, const glm::dvec3& p) {
  double total = 0.0;
  for (const auto& t : s.triangles) {
    const glm::dvec3 a = s.vertices[t[0]] - p, b = s.vertices[t[1]] - p, c = s.vertices[t[2]] - p;
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(b, c) * la + glm::dot(c, a) * lb;
    total += 2.0 * std::atan2(num, den);
  }
  return total / (4.0 * std::numbers::pi);
}

void check_options(const TetMeshOptions& o) {
  if (!(o.max_radius_edge >= 1.0) || !std::isfinite(o.max_radius_edge))
    throw ConfigError(
        fmt::format("tet meshing: max_radius_edge = {} must be >= 1.0 (TetGen's refinement may not terminate below)",
                    o.max_radius_edge));
  if (!(o.min_dihedral_deg >= 0.0 && o.min_dihedral_deg < 70.0))
    throw ConfigError(
        fmt::format("tet meshing: min_dihedral_deg = {} must be in [0, 70) (a regular tetrahedron's is 70.5 degrees)",
                    o.min_dihedral_deg));
  if (!(o.max_volume_mm3 >= 0.0) || !std::isfinite(o.max_volume_mm3))
    throw ConfigError(fmt::format("tet meshing: max_volume_mm3 = {} must be >= 0 (0 = no bound)", o.max_volume_mm3));
  if (!(o.time_limit_s > 0.0) || !std::isfinite(o.time_limit_s))
    throw ConfigError(fmt::format("tet meshing: time_limit_s = {} must be a number of seconds > 0 (the default is 600)",
                                  o.time_limit_s));
}

std::string build_switches(const TetMeshOptions& o, const std::vector<RegionSeed>& regions) {
  std::string s = fmt::format("pq{:g}/{:g}", o.max_radius_edge, o.min_dihedral_deg);
  if (o.max_volume_mm3 > 0.0) s += fmt::format("a{:g}", o.max_volume_mm3);
  // A bare "a" makes TetGen read each region's own volume bound from the region list.
  if (std::any_of(regions.begin(), regions.end(), [](const RegionSeed& r) { return r.max_volume_mm3 > 0.0; })) s += "a";
  if (!regions.empty()) s += "A";
  if (o.no_boundary_steiner) s += "Y";
  s += "Q";
  return s;
}

void fill_input(const TriMesh& mesh, const std::vector<RegionSeed>& regions, tetgenio& in) {
  detail::fill_tetgen_surface(mesh, in);
  if (regions.empty()) return;
  // x, y, z, attribute, volume bound per region; attribute r + 1 so that 0 means "no seeded region".
  in.numberofregions = static_cast<int>(regions.size());
  in.regionlist = new REAL[5 * regions.size()];
  for (std::size_t r = 0; r < regions.size(); ++r) {
    for (int k = 0; k < 3; ++k) in.regionlist[5 * r + k] = regions[r].point[k];
    in.regionlist[5 * r + 3] = static_cast<REAL>(r + 1);
    in.regionlist[5 * r + 4] = regions[r].max_volume_mm3 > 0.0 ? regions[r].max_volume_mm3 : -1.0;
  }
}

static_assert(std::is_same_v<REAL, double>, "TetGen built with single-precision REAL");

// What the mesh is built from: TetGen's points, tetrahedra and their attributes, viewed in a tetgenio of this
// process or in the arrays a child process sent.
struct TetgenArrays {
  int first_number = 0, corners = 0, attributes = 0;
  std::int64_t points = 0, tets = 0;
  const double* point = nullptr;      // 3 a point
  const int* tet = nullptr;           // `corners` a tetrahedron
  const double* attribute = nullptr;  // `attributes` a tetrahedron
};

TetgenArrays arrays_of(const tetgenio& out) {
  return {out.firstnumber,     out.numberofcorners,         out.numberoftetrahedronattributes,
          out.numberofpoints,  out.numberoftetrahedra,      out.pointlist,
          out.tetrahedronlist, out.tetrahedronattributelist};
}

// What surrounds a TetGen failure in a message.
struct TetgenCall {
  const std::string& switches;
  std::size_t surface_triangles;
};

[[noreturn]] void throw_tetgen_error(int code, const TetgenCall& call) {
  if (code == 1)
    throw ResourceError(fmt::format("tet meshing: TetGen ran out of memory (switches \"{}\", {} surface triangles)",
                                    call.switches, call.surface_triangles));
  throw InvalidInputError(fmt::format("tet meshing: {} (switches \"{}\", {} surface triangles)", tetgen_failure(code),
                                      call.switches, call.surface_triangles));
}

// TetGen in this process: its exit codes (thrown as int) become the exceptions above.
void run_tetgen_here(std::string switches, tetgenio& in, tetgenio& out, const TetgenCall& call) {
  try {
    tetrahedralize(switches.data(), &in, &out);
  } catch (int code) {
    throw_tetgen_error(code, call);
  } catch (const std::bad_alloc&) {
    throw_tetgen_error(1, call);
  }
}

// What the child process sends first: how TetGen ended and the sizes of the arrays that follow (points as
// 3 doubles each, then tetrahedra as `corners` ints each, then their `attributes` doubles each), raw, in this
// machine's byte order: the parent is the same program on the same machine.
struct ChildHeader {
  enum Status : std::int32_t { meshed = 0, tetgen_error = 1 };
  std::int32_t status = meshed;
  std::int32_t tetgen_code = 0;  // tetgen_error: TetGen's exit code (1 = out of memory)
  std::int32_t first_number = 0, corners = 0, attributes = 0, unused = 0;
  std::int64_t points = 0, tets = 0;
};

void tetgen_child(const std::string& switches, tetgenio& in, int fd) {
  ChildHeader header;
  tetgenio out;
  try {
    std::string s = switches;
    tetrahedralize(s.data(), &in, &out);
  } catch (int code) {
    header.status = ChildHeader::tetgen_error;
    header.tetgen_code = code;
  } catch (const std::bad_alloc&) {
    header.status = ChildHeader::tetgen_error;
    header.tetgen_code = 1;
  }
  if (header.status == ChildHeader::meshed) {
    header.first_number = out.firstnumber;
    header.corners = out.numberofcorners;
    header.attributes = out.tetrahedronattributelist ? out.numberoftetrahedronattributes : 0;
    header.points = out.pointlist ? out.numberofpoints : 0;
    header.tets = out.tetrahedronlist ? out.numberoftetrahedra : 0;
  }
  if (!detail::write_all(fd, &header, sizeof header) || header.status != ChildHeader::meshed) return;
  if (detail::write_all(fd, out.pointlist, sizeof(double) * 3 * static_cast<std::size_t>(header.points)) &&
      detail::write_all(fd, out.tetrahedronlist, sizeof(int) * static_cast<std::size_t>(header.corners * header.tets)))
    detail::write_all(fd, out.tetrahedronattributelist,
                      sizeof(double) * static_cast<std::size_t>(header.attributes * header.tets));
}

// The arrays a child process sent, read straight into their place (the parent holds one copy of the mesh).
struct ChildMesh {
  ChildHeader header;
  std::vector<double> points, attributes;
  std::vector<int> tets;
  TetgenArrays arrays() const {
    return {header.first_number, header.corners, header.attributes, header.points,
            header.tets,         points.data(),  tets.data(),       attributes.data()};
  }
};

// TetGen in a forked child process under the time limit; its errors, its crash or its time running out become
// the exceptions tetrahedralize_surface promises.
ChildMesh run_tetgen_in_child(const std::string& switches, tetgenio& in, const TetMeshOptions& options,
                              const TetgenCall& call) {
  ChildMesh mesh;
  bool sizes_valid = true;
  const detail::ForkedOutcome outcome = detail::run_in_forked_child(
      [&](int fd) { tetgen_child(switches, in, fd); },
      [&](detail::ChildReader& reader) {
        ChildHeader& h = mesh.header;
        if (!reader.read_exact(&h, sizeof h)) return false;
        if (h.status != ChildHeader::meshed) return true;
        // Sizes beyond these are not from a child that meshed (TetGen counts in int).
        sizes_valid = h.points >= 0 && h.points <= INT32_MAX && h.tets >= 0 && h.tets <= INT32_MAX && h.corners >= 0 &&
                      h.corners <= 10 && h.attributes >= 0 && h.attributes <= 64;
        if (!sizes_valid) return true;
        mesh.points.resize(3 * static_cast<std::size_t>(h.points));
        mesh.tets.resize(static_cast<std::size_t>(h.corners) * static_cast<std::size_t>(h.tets));
        mesh.attributes.resize(static_cast<std::size_t>(h.attributes) * static_cast<std::size_t>(h.tets));
        return reader.read_exact(mesh.points.data(), sizeof(double) * mesh.points.size()) &&
               reader.read_exact(mesh.tets.data(), sizeof(int) * mesh.tets.size()) &&
               reader.read_exact(mesh.attributes.data(), sizeof(double) * mesh.attributes.size());
      },
      options.time_limit_s);
  using End = detail::ForkedOutcome::End;
  switch (outcome.end) {
    case End::timed_out:
      throw ResourceError(fmt::format(
          "tet meshing: TetGen did not finish within {:g} s (time_limit_s; switches \"{}\", {} surface triangles) "
          "and was stopped; ask for a coarser mesh: a larger edge length of the surface, a larger radius-edge "
          "bound (max_radius_edge, now {:g}), a looser minimum dihedral angle (min_dihedral_deg, now {:g}) or a "
          "larger volume bound, or allow more time",
          options.time_limit_s, call.switches, call.surface_triangles, options.max_radius_edge,
          options.min_dihedral_deg));
    case End::signalled:
      // Nobody else sends SIGKILL to a child of ours but the kernel's out-of-memory killer.
      if (outcome.signal == SIGKILL)
        throw ResourceError(fmt::format(
            "tet meshing: TetGen's process was killed ({}; the system's out-of-memory killer does this) after "
            "{:.1f} s (switches \"{}\", {} surface triangles); ask for a coarser mesh or give it more memory",
            outcome.signal_description(), outcome.seconds, call.switches, call.surface_triangles));
      throw InvalidInputError(fmt::format(
          "tet meshing: TetGen crashed ({}) on this surface (switches \"{}\", {} surface triangles); nearly "
          "coincident or nearly touching triangles can do this: try no_boundary_steiner (-Y), a looser "
          "min_dihedral_deg or repair the surface",
          outcome.signal_description(), call.switches, call.surface_triangles));
    case End::exited:
      throw InvalidInputError(fmt::format(
          "tet meshing: TetGen's process ended (exit status {}) before it sent the mesh (switches \"{}\", {} "
          "surface triangles)",
          outcome.exit_status, call.switches, call.surface_triangles));
    case End::completed:
      break;
  }
  if (mesh.header.status == ChildHeader::tetgen_error) throw_tetgen_error(mesh.header.tetgen_code, call);
  if (!sizes_valid)
    throw InvalidInputError(
        fmt::format("tet meshing: TetGen's process sent sizes no mesh has ({} points, {} "
                    "tetrahedra of {} corners)",
                    mesh.header.points, mesh.header.tets, mesh.header.corners));
  return mesh;
}

struct TetShape {
  double volume = 0.0, radius_edge = 0.0;
  std::array<double, 6> dihedral_deg{};
};

// From the corners of a positive tetrahedron: the circumradius |a^2 (b x c) + b^2 (c x a) + c^2 (a x b)| / (2 det)
// over the shortest edge, and the dihedral angles pi - angle(grad l_i, grad l_j) between the faces opposite
// corners i and j, the gradients of the barycentric coordinates being the rows of [a b c]^-1.
TetShape tet_shape(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3) {
  const glm::dvec3 a = p1 - p0, b = p2 - p0, c = p3 - p0;
  const double det = glm::dot(a, glm::cross(b, c));
  TetShape s;
  s.volume = det / 6.0;
  const glm::dvec3 num =
      glm::dot(a, a) * glm::cross(b, c) + glm::dot(b, b) * glm::cross(c, a) + glm::dot(c, c) * glm::cross(a, b);
  const double circumradius = glm::length(num) / (2.0 * det);
  const double shortest =
      std::sqrt(std::min({glm::dot(a, a), glm::dot(b, b), glm::dot(c, c), glm::dot(p2 - p1, p2 - p1),
                          glm::dot(p3 - p1, p3 - p1), glm::dot(p3 - p2, p3 - p2)}));
  s.radius_edge = circumradius / shortest;
  const glm::dmat3 inverse_t = glm::transpose(glm::inverse(glm::dmat3(a, b, c)));
  std::array<glm::dvec3, 4> grad{glm::dvec3(0.0), inverse_t[0], inverse_t[1], inverse_t[2]};
  grad[0] = -(grad[1] + grad[2] + grad[3]);
  int e = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      const double cosine = glm::dot(grad[i], grad[j]) / (glm::length(grad[i]) * glm::length(grad[j]));
      s.dihedral_deg[e++] = 180.0 - std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi;
    }
  return s;
}

}  // namespace

nlohmann::json TetMeshQuality::to_json() const {
  return {{"tetrahedra", tetrahedra},
          {"nodes", nodes},
          {"min_volume_mm3", min_volume_mm3},
          {"max_volume_mm3", max_volume_mm3},
          {"median_volume_mm3", median_volume_mm3},
          {"total_volume_mm3", total_volume_mm3},
          {"worst_radius_edge", worst_radius_edge},
          {"worst_min_dihedral_deg", worst_min_dihedral_deg},
          {"above_radius_edge_bound", above_radius_edge_bound},
          {"below_dihedral_bound", below_dihedral_bound},
          {"dihedral_histogram_10deg", dihedral_histogram},
          {"radius_edge_histogram_0.25_from_0.5", radius_edge_histogram},
          {"flipped", flipped},
          {"tetgen_seconds", tetgen_seconds},
          {"seconds", seconds}};
}

TetMeshResult tetrahedralize_surface(const TriMesh& closed_surface, const std::vector<RegionSeed>& regions,
                                     const TetMeshOptions& options,
                                     const std::vector<std::array<std::int32_t, 3>>& interior_triangles) {
  const auto t_start = std::chrono::steady_clock::now();
  check_options(options);
  check_surface(closed_surface);
  for (std::size_t r = 0; r < regions.size(); ++r) {
    const RegionSeed& seed = regions[r];
    if (seed.name.empty() || seed.name == "UNASSIGNED")
      throw ConfigError(
          fmt::format("tet meshing: region seed {} is named '{}'; give it a name other than "
                      "UNASSIGNED",
                      r, seed.name));
    if (!(seed.max_volume_mm3 >= 0.0) || !std::isfinite(seed.max_volume_mm3))
      throw ConfigError(fmt::format("tet meshing: region {} has max_volume_mm3 = {}; it must be >= 0", seed.name,
                                    seed.max_volume_mm3));
    if (!std::isfinite(seed.point.x + seed.point.y + seed.point.z) ||
        std::abs(winding_number(closed_surface, seed.point)) < 0.5)
      throw InvalidInputError(
          fmt::format("tet meshing: the seed of region {} at ({:g}, {:g}, {:g}) mm is not inside "
                      "the surface",
                      seed.name, seed.point.x, seed.point.y, seed.point.z));
  }

  // The piecewise linear complex TetGen meshes: the closed surface and the interior facets.
  TriMesh plc = closed_surface;
  for (const auto& t : interior_triangles) {
    for (std::int32_t v : t)
      if (v < 0 || static_cast<std::size_t>(v) >= plc.vertices.size())
        throw InvalidInputError(
            fmt::format("tet meshing: an interior triangle refers to vertex {} of {}", v, plc.vertices.size()));
    plc.triangles.push_back(t);
  }

  TetMeshResult result;
  result.switches = build_switches(options, regions);
  // TetGen 1.5's refinement ("pq") can crash on a self-intersecting surface instead of throwing its error 3, so
  // its intersection detection (-d), which does report, runs first.
  const TetgenCheckResult check = tetgen_check(plc);
  if (!check.detect_ran)
    throw InvalidInputError(fmt::format("tet meshing: TetGen's intersection check failed: {} (switches \"{}\" not run)",
                                        check.error, result.switches));
  if (!check.self_intersection_free)
    throw InvalidInputError(fmt::format(
        "tet meshing: the surface intersects itself: TetGen -d finds {} of its {} triangles crossing or overlapping "
        "another (first: triangle {}); switches \"{}\" not run",
        check.intersecting_triangles.size(), plc.triangle_count(), check.intersecting_triangles.front(),
        result.switches));
  tetgenio in, here;
  fill_input(plc, regions, in);
  const TetgenCall call{result.switches, closed_surface.triangle_count()};
  const auto t_tetgen = std::chrono::steady_clock::now();
  ChildMesh child;
  TetgenArrays out;
  if (options.run_in_child_process) {
    child = run_tetgen_in_child(result.switches, in, options, call);
    out = child.arrays();
  } else {
    run_tetgen_here(result.switches, in, here, call);
    out = arrays_of(here);
  }
  result.quality.tetgen_seconds = seconds_since(t_tetgen);
  if (out.tets <= 0 || out.corners < 4 || out.tet == nullptr || out.point == nullptr)
    throw InvalidInputError(
        fmt::format("tet meshing: TetGen returned no tetrahedra (switches \"{}\")", result.switches));

  // Keep only the points the tetrahedra use (input vertices no triangle refers to may be left over).
  const int base = out.first_number;
  const auto tet_count = static_cast<std::size_t>(out.tets);
  std::vector<std::int32_t> node_of(static_cast<std::size_t>(out.points), -1);
  FemModel& model = result.model;
  model.tets.resize(tet_count);
  for (std::size_t t = 0; t < tet_count; ++t)
    for (int k = 0; k < 4; ++k) {
      const std::int64_t p = out.tet[t * static_cast<std::size_t>(out.corners) + static_cast<std::size_t>(k)] - base;
      if (p < 0 || p >= out.points)
        throw InvalidInputError(
            fmt::format("tet meshing: TetGen's tetrahedron {} refers to point {} of {}", t, p, out.points));
      auto& node = node_of[static_cast<std::size_t>(p)];
      if (node < 0) {
        node = static_cast<std::int32_t>(model.nodes.size());
        model.nodes.emplace_back(out.point[3 * p], out.point[3 * p + 1], out.point[3 * p + 2]);
      }
      model.tets[t][static_cast<std::size_t>(k)] = node;
    }

  TetMeshQuality& q = result.quality;
  q.dihedral_histogram.assign(kHistogramBins, 0);
  q.radius_edge_histogram.assign(kRadiusEdgeBins, 0);
  q.worst_min_dihedral_deg = 180.0;
  std::vector<double> volumes(tet_count);
  for (std::size_t t = 0; t < tet_count; ++t) {
    Tet4& tet = model.tets[t];
    const auto corner = [&](int k) { return model.nodes[static_cast<std::size_t>(tet[static_cast<std::size_t>(k)])]; };
    const double longest = std::max({glm::length(corner(1) - corner(0)), glm::length(corner(2) - corner(0)),
                                     glm::length(corner(3) - corner(0)), glm::length(corner(2) - corner(1)),
                                     glm::length(corner(3) - corner(1)), glm::length(corner(3) - corner(2))});
    double volume = signed_volume(model, t);
    // Relative to the cube of the longest edge, so the test does not depend on the model's scale.
    if (!(std::abs(volume) > 1e-12 * longest * longest * longest))
      throw InvalidInputError(fmt::format(
          "tet meshing: TetGen's tetrahedron {} has volume {:.3g} mm^3 (longest edge {:.3g} mm), degenerate; the "
          "surface may have nearly coincident facets (switches \"{}\")",
          t, volume, longest, result.switches));
    if (volume < 0.0) {
      std::swap(tet[0], tet[1]);
      ++q.flipped;
      volume = -volume;
    }
    const TetShape shape = tet_shape(corner(0), corner(1), corner(2), corner(3));
    volumes[t] = volume;
    q.total_volume_mm3 += volume;
    q.worst_radius_edge = std::max(q.worst_radius_edge, shape.radius_edge);
    q.above_radius_edge_bound += shape.radius_edge > options.max_radius_edge;
    ++q.radius_edge_histogram[static_cast<std::size_t>(
        std::clamp(static_cast<int>(std::floor((shape.radius_edge - kRadiusEdgeFirst) / kRadiusEdgeBin)), 0,
                   kRadiusEdgeBins - 1))];
    q.below_dihedral_bound +=
        *std::min_element(shape.dihedral_deg.begin(), shape.dihedral_deg.end()) < options.min_dihedral_deg;
    for (double d : shape.dihedral_deg) {
      q.worst_min_dihedral_deg = std::min(q.worst_min_dihedral_deg, d);
      ++q.dihedral_histogram[static_cast<std::size_t>(std::clamp(static_cast<int>(d / 10.0), 0, kHistogramBins - 1))];
    }
  }
  q.tetrahedra = static_cast<std::int64_t>(tet_count);
  q.nodes = static_cast<std::int64_t>(model.nodes.size());
  q.min_volume_mm3 = *std::min_element(volumes.begin(), volumes.end());
  q.max_volume_mm3 = *std::max_element(volumes.begin(), volumes.end());
  std::nth_element(volumes.begin(), volumes.begin() + static_cast<std::ptrdiff_t>(tet_count / 2), volumes.end());
  q.median_volume_mm3 = volumes[tet_count / 2];

  // Element sets from TetGen's region attribute r + 1 (0, or no attribute: a region no seed marks).
  result.region_of_tet.assign(tet_count, -1);
  const int attributes = out.attributes;
  if (!regions.empty() && attributes > 0 && out.attribute != nullptr)
    for (std::size_t t = 0; t < tet_count; ++t) {
      const auto a = static_cast<long>(std::lround(out.attribute[t * static_cast<std::size_t>(attributes)]));
      if (a >= 1 && a <= static_cast<long>(regions.size())) result.region_of_tet[t] = static_cast<std::int32_t>(a - 1);
    }
  model.element_sets.resize(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) model.element_sets[r].name = regions[r].name;
  ElementSet unassigned{"UNASSIGNED", {}, ""};
  for (std::size_t t = 0; t < tet_count; ++t) {
    const std::int32_t r = result.region_of_tet[t];
    (r >= 0 ? model.element_sets[static_cast<std::size_t>(r)] : unassigned)
        .elements.push_back(static_cast<std::int32_t>(t));
  }
  if (!unassigned.elements.empty()) model.element_sets.push_back(std::move(unassigned));
  q.seconds = seconds_since(t_start);
  return result;
}

}  // namespace ivorybill::fem
