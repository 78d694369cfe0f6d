#include "fem/tetgen_check.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <map>
#include <string>

#include <fmt/format.h>

#include "core/error.h"
#include "fem/tetgen_surface.h"

namespace ivorybill::fem {
namespace {

// TetGen 1.5's exit codes (tetgen.cxx terminatetetgen and its callers).
std::string tetgen_error(int code) {
  switch (code) {
    case 1:
      return "TetGen error 1 (out of memory)";
    case 2:
      return "TetGen error 2 (internal error)";
    case 3:
      return "TetGen error 3 (self-intersection in the input)";
    case 4:
      return "TetGen error 4 (a very small input feature)";
    case 5:
      return "TetGen error 5 (two very close input facets)";
    case 10:
      return "TetGen error 10 (invalid input)";
    default:
      return fmt::format("TetGen error {}", code);
  }
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

nlohmann::json TetgenCheckResult::to_json() const {
  return {{"detect_ran", detect_ran},
          {"self_intersection_free", self_intersection_free},
          {"intersecting_triangles", intersecting_triangles.size()},
          {"tetrahedralized", tetrahedralized},
          {"tetrahedra", tetrahedra},
          {"tet_points", tet_points},
          {"error", error},
          {"detect_seconds", detect_seconds},
          {"tetrahedralize_seconds", tetrahedralize_seconds}};
}

TetgenCheckResult tetgen_check(const TriMesh& mesh, const TetgenCheckOptions& options,
                               const ProgressCallback& progress) {
  if (mesh.empty()) throw InvalidInputError("TetGen check: the mesh has no triangles");
  if (const std::string problem = vertex_index_problem(mesh); !problem.empty())
    throw InvalidInputError("TetGen check: " + problem);
  TetgenCheckResult r;
  report_progress(progress, "TetGen check", 0.0);
  {
    const auto t0 = std::chrono::steady_clock::now();
    tetgenio in, out;
    detail::fill_tetgen_surface(mesh, in);
    std::string switches = "dQ";  // d: detect intersecting facets; Q: quiet
    try {
      tetrahedralize(switches.data(), &in, &out);
      r.detect_ran = true;
    } catch (int code) {
      r.error = tetgen_error(code);
    }
    r.detect_seconds = seconds_since(t0);
    if (r.detect_ran) {
      // -d leaves only the intersecting facets in the output, over the output's points: map them back to
      // input triangles through their corner positions (TetGen may renumber or merge points).
      std::map<std::array<double, 3>, std::int32_t> index_of;
      for (std::int32_t i = 0; i < static_cast<std::int32_t>(mesh.vertices.size()); ++i)
        index_of.emplace(std::array<double, 3>{mesh.vertices[i].x, mesh.vertices[i].y, mesh.vertices[i].z}, i);
      std::map<std::array<std::int32_t, 3>, std::int64_t> triangle_of;
      for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        std::array<std::int32_t, 3> key = mesh.triangles[f];
        std::sort(key.begin(), key.end());
        triangle_of.emplace(key, static_cast<std::int64_t>(f));
      }
      const int base = out.firstnumber;
      for (int f = 0; f < out.numberoftrifaces; ++f) {
        std::array<std::int32_t, 3> key{};
        bool found = true;
        for (int k = 0; k < 3; ++k) {
          const int p = out.trifacelist[3 * f + k] - base;
          if (p < 0 || p >= out.numberofpoints) {
            found = false;
            break;
          }
          const std::array<double, 3> xyz{out.pointlist[3 * p], out.pointlist[3 * p + 1], out.pointlist[3 * p + 2]};
          const auto it = index_of.find(xyz);
          if (it == index_of.end()) {
            found = false;
            break;
          }
          key[k] = it->second;
        }
        std::sort(key.begin(), key.end());
        const auto t = found ? triangle_of.find(key) : triangle_of.end();
        // A face TetGen reports but that cannot be mapped back still counts, as -1.
        r.intersecting_triangles.push_back(t != triangle_of.end() ? t->second : -1);
      }
      r.self_intersection_free = r.intersecting_triangles.empty();
    }
  }
  report_progress(progress, "TetGen check", options.tetrahedralize ? 0.3 : 1.0);
  if (options.tetrahedralize && r.self_intersection_free) {
    const auto t0 = std::chrono::steady_clock::now();
    tetgenio in, out;
    detail::fill_tetgen_surface(mesh, in);
    std::string switches = "pQ";  // p: tetrahedralize the piecewise linear complex; no quality refinement
    try {
      tetrahedralize(switches.data(), &in, &out);
      r.tetrahedralized = out.numberoftetrahedra > 0;
      r.tetrahedra = out.numberoftetrahedra;
      r.tet_points = out.numberofpoints;
      if (!r.tetrahedralized) r.error = "TetGen returned no tetrahedra";
    } catch (int code) {
      r.error = tetgen_error(code);
    }
    r.tetrahedralize_seconds = seconds_since(t0);
    report_progress(progress, "TetGen check", 1.0);
  }
  return r;
}

}  // namespace ivorybill::fem
