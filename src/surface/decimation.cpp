#include "surface/decimation.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <map>
#include <vector>

#include <fmt/format.h>
#include <meshoptimizer.h>

#include "core/error.h"

namespace ivorybill::surface {

std::string DecimationOptions::validate() const {
  const bool has_target = target_triangles != 0, has_reduction = reduction != 0.0, has_vertices = target_vertices != 0;
  if (int(has_target) + int(has_reduction) + int(has_vertices) != 1)
    return fmt::format("set exactly one of target_triangles ({}), target_vertices ({}) and reduction ({})",
                       target_triangles, target_vertices, reduction);
  if (has_vertices && target_vertices < 4) return fmt::format("target_vertices is {}; must be >= 4", target_vertices);
  if (!(vertex_tolerance > 0.0 && vertex_tolerance < 1.0))
    return fmt::format("vertex_tolerance is {}; allowed (0, 1)", vertex_tolerance);
  if (has_target && target_triangles < 1) return fmt::format("target_triangles is {}; must be >= 1", target_triangles);
  if (has_reduction && !(reduction > 0.0 && reduction < 1.0))
    return fmt::format("reduction is {}; allowed (0, 1), e.g. 0.9 keeps 10 % of the triangles", reduction);
  if (!(max_error_mm > 0.0)) return fmt::format("max_error_mm is {}; must be > 0 (infinity: no limit)", max_error_mm);
  return {};
}

nlohmann::json DecimationResult::to_json() const {
  return {{"triangles_before", triangles_before}, {"target_triangles", target_triangles},
          {"triangles_after", triangles_after},   {"welded_vertices", welded_vertices},
          {"vertices_before", vertices_before},   {"target_vertices", target_vertices},
          {"vertices_after", vertices_after},     {"passes", passes},     {"pillows_removed", pillows_removed},
          {"error_mm", error_mm}};
}

DecimationResult decimate(const TriMesh& mesh, const DecimationOptions& options, const ProgressCallback& progress) {
  if (const std::string problem = options.validate(); !problem.empty()) throw ConfigError("decimation: " + problem);
  if (mesh.empty()) throw InvalidInputError("decimation: the mesh has no triangles");
  DecimationResult result;
  const auto nf = static_cast<std::int64_t>(mesh.triangles.size());
  result.triangles_before = nf;
  result.target_triangles = options.target_triangles != 0 ? options.target_triangles
                            : options.reduction != 0.0   ? std::max<std::int64_t>(1, std::llround(nf * (1.0 - options.reduction)))
                                                         : nf;
  if (result.target_triangles > nf)
    throw InvalidInputError(fmt::format("decimation target of {} triangles is larger than the mesh's {} triangles",
                                        result.target_triangles, nf));
  report_progress(progress, "decimation", 0.0);

  // Weld: meshopt_simplify collapses edges between shared vertices; duplicated positions (a triangle soup
  // read from STL) would be seams it may not cross. Exact equality of the double positions.
  const std::size_t index_count = 3 * mesh.triangles.size();
  const auto* indices = reinterpret_cast<const unsigned int*>(mesh.triangles.data());
  static_assert(sizeof(mesh.triangles[0]) == 3 * sizeof(unsigned int), "triangles must be three packed int32");
  std::vector<unsigned int> remap(mesh.vertices.size());
  const std::size_t unique = meshopt_generateVertexRemap(remap.data(), indices, index_count, mesh.vertices.data(),
                                                        mesh.vertices.size(), sizeof(glm::dvec3));
  std::vector<unsigned int> welded(index_count);
  meshopt_remapIndexBuffer(welded.data(), indices, index_count, remap.data());
  std::vector<glm::dvec3> positions(unique);
  meshopt_remapVertexBuffer(positions.data(), mesh.vertices.data(), mesh.vertices.size(), sizeof(glm::dvec3),
                            remap.data());
  std::int64_t referenced = 0;
  {
    std::vector<char> used(mesh.vertices.size(), 0);
    for (std::size_t i = 0; i < index_count; ++i) used[indices[i]] = 1;
    for (char u : used) referenced += u;
  }
  result.welded_vertices = referenced - static_cast<std::int64_t>(unique);
  result.vertices_before = static_cast<std::int64_t>(unique);
  if (options.target_vertices != 0) {
    result.target_vertices = options.target_vertices;
    if (options.target_vertices > result.vertices_before)
      throw InvalidInputError(fmt::format("decimation target of {} vertices is larger than the mesh's {} vertices",
                                          options.target_vertices, result.vertices_before));
    // First guess from the vertex/triangle ratio of the input; corrected after each pass below.
    result.target_triangles = std::clamp<std::int64_t>(
        std::llround(static_cast<double>(nf) * options.target_vertices / result.vertices_before), 1, nf);
  }

  // meshoptimizer works in float: positions relative to the bounding-box centre keep ~1e-4 mm resolution
  // even for a scanner frame whose origin is far from the specimen.
  glm::dvec3 lo(DBL_MAX), hi(-DBL_MAX);
  for (const auto& p : positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const glm::dvec3 centre = 0.5 * (lo + hi);
  std::vector<float> xyz(3 * unique);
  for (std::size_t i = 0; i < unique; ++i) {
    const glm::dvec3 p = positions[i] - centre;
    xyz[3 * i] = static_cast<float>(p.x), xyz[3 * i + 1] = static_cast<float>(p.y), xyz[3 * i + 2] = static_cast<float>(p.z);
  }
  // target_error is relative to the mesh extent (meshopt_simplifyScale); result_error likewise.
  const float scale = meshopt_simplifyScale(xyz.data(), unique, 3 * sizeof(float));
  const float target_error =
      std::isinf(options.max_error_mm) || scale <= 0.0f ? FLT_MAX : static_cast<float>(options.max_error_mm / scale);
  std::vector<unsigned int> simplified(index_count);
  std::size_t out_count = 0;
  auto simplify = [&](std::int64_t target_triangles) {
    float result_error = 0.0f;
    out_count = meshopt_simplify(simplified.data(), welded.data(), index_count, xyz.data(), unique, 3 * sizeof(float),
                                 static_cast<std::size_t>(3 * target_triangles), target_error,
                                 options.lock_boundary ? static_cast<unsigned>(meshopt_SimplifyLockBorder) : 0u,
                                 &result_error);
    result.error_mm = static_cast<double>(result_error) * scale;
  };
  auto count_vertices = [&] {
    std::vector<char> used(unique, 0);
    std::int64_t n = 0;
    for (std::size_t i = 0; i < out_count; ++i) n += !used[simplified[i]], used[simplified[i]] = 1;
    return n;
  };
  simplify(result.target_triangles);
  if (options.target_vertices != 0) {
    // meshoptimizer targets indices; the vertex count follows the triangle count almost linearly, so a
    // secant-like correction of the triangle target converges in two or three passes.
    const auto tv = static_cast<double>(options.target_vertices);
    std::int64_t best_target = result.target_triangles, got = count_vertices();
    double best_miss = std::abs(got - tv);
    for (int pass = 1; pass < 8 && best_miss > options.vertex_tolerance * tv; ++pass) {
      const std::int64_t next = std::clamp<std::int64_t>(
          std::llround(static_cast<double>(result.target_triangles) + 2.0 * (tv - static_cast<double>(got))), 1, nf);
      if (next == result.target_triangles) break;
      result.target_triangles = next;
      simplify(next);
      ++result.passes;
      got = count_vertices();
      if (std::abs(got - tv) < best_miss) best_miss = std::abs(got - tv), best_target = next;
    }
    if (best_target != result.target_triangles) {
      result.target_triangles = best_target;
      simplify(best_target);
      ++result.passes;
    }
  }
  report_progress(progress, "decimation", 0.9);

  // Collapses can fold two triangles onto each other, back to back (a "pillow" of zero volume): their
  // shared edges then carry four triangles and the surface stops being manifold. Both go; a duplicate
  // with the same orientation goes alone.
  {
    std::map<std::array<unsigned, 3>, std::size_t> seen;  // sorted corners -> first triangle
    std::vector<char> drop(out_count / 3, 0);
    for (std::size_t t = 0; t < out_count / 3; ++t) {
      std::array<unsigned, 3> key = {simplified[3 * t], simplified[3 * t + 1], simplified[3 * t + 2]};
      std::sort(key.begin(), key.end());
      auto [it, fresh] = seen.emplace(key, t);
      if (fresh) continue;
      const std::size_t u = it->second;
      // Same orientation when some rotation of t's corners equals u's.
      bool same = false;
      for (int r = 0; r < 3; ++r)
        same = same || (simplified[3 * t + r] == simplified[3 * u] && simplified[3 * t + (r + 1) % 3] == simplified[3 * u + 1]);
      drop[t] = 1;
      if (!same && !drop[u]) drop[u] = 1, ++result.pillows_removed;
    }
    std::size_t kept = 0;
    for (std::size_t t = 0; t < out_count / 3; ++t)
      if (!drop[t]) std::copy_n(&simplified[3 * t], 3, &simplified[3 * kept++]);
    out_count = 3 * kept;
  }

  // Compact: only vertices still referenced, in first-use order, with their exact double positions.
  std::vector<std::int32_t> new_index(unique, -1);
  TriMesh& out = result.mesh;
  out.triangles.resize(out_count / 3);
  for (std::size_t i = 0; i < out_count; ++i) {
    std::int32_t& n = new_index[simplified[i]];
    if (n < 0) {
      n = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(positions[simplified[i]]);
    }
    out.triangles[i / 3][i % 3] = n;
  }
  result.triangles_after = static_cast<std::int64_t>(out.triangles.size());
  result.vertices_after = static_cast<std::int64_t>(out.vertices.size());
  if (out.empty())
    throw InvalidInputError(fmt::format("decimation of {} triangles to {} left no triangles", nf, result.target_triangles));
  report_progress(progress, "decimation", 1.0);
  return result;
}

}  // namespace ivorybill::surface
