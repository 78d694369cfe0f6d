#include "motion/skin_weights.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <Eigen/SparseCholesky>

#include "core/error.h"
#include "motion/mesh_laplacian.h"
#include "motion/segment_visibility.h"

namespace ivorybill::motion {

namespace {

using Clock = std::chrono::steady_clock;

// How far inside the mesh a vertex's visibility segments start, as a fraction of its shortest edge: small
// beside any feature the mesh resolves, large beside rounding.
constexpr double kInsetFraction = 1.0e-3;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

bool finite(const glm::dvec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// The bones' joint names, first appearance first, and each bone's index among them.
std::vector<std::string> joint_names(const std::vector<SkinBone>& bones, std::vector<int>& bone_joint) {
  std::vector<std::string> names;
  bone_joint.resize(bones.size());
  for (std::size_t b = 0; b < bones.size(); ++b) {
    const auto it = std::find(names.begin(), names.end(), bones[b].joint);
    bone_joint[b] = static_cast<int>(it - names.begin());
    if (it == names.end()) names.push_back(bones[b].joint);
  }
  return names;
}

// Per vertex the 4 largest of dense [joint][vertex] weights, negatives as 0, renormalised. Returns the
// vertices whose kept weights are all zero (the caller decides what they get).
std::vector<std::size_t> keep_largest(const std::vector<std::vector<float>>& dense, std::size_t vertex_count,
                                      float min_weight, SkinBinding& binding) {
  binding.joint_index.assign(vertex_count, {});
  binding.weight.assign(vertex_count, {});
  std::vector<std::size_t> empty;
  std::vector<std::pair<float, std::uint16_t>> candidates(dense.size());
  for (std::size_t v = 0; v < vertex_count; ++v) {
    for (std::size_t j = 0; j < dense.size(); ++j)
      candidates[j] = {dense[j][v] >= min_weight ? dense[j][v] : 0.0f, static_cast<std::uint16_t>(j)};
    const std::size_t keep = std::min<std::size_t>(kMaxInfluences, candidates.size());
    // Largest first; equal weights by joint order, so the result does not depend on the sort.
    std::partial_sort(
        candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep), candidates.end(),
        [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    double sum = 0.0;
    for (std::size_t k = 0; k < keep; ++k) sum += candidates[k].first;
    if (!(sum > 0.0)) {
      empty.push_back(v);
      continue;
    }
    for (std::size_t k = 0; k < keep; ++k) {
      if (candidates[k].first <= 0.0f) break;
      binding.joint_index[v][k] = candidates[k].second;
      binding.weight[v][k] = static_cast<float>(candidates[k].first / sum);
    }
  }
  return empty;
}

void bind_wholly(SkinBinding& binding, std::size_t v, int joint) {
  binding.joint_index[v] = {static_cast<std::uint16_t>(joint), 0, 0, 0};
  binding.weight[v] = {1.0f, 0.0f, 0.0f, 0.0f};
}

// Connected components of the mesh (vertices joined by triangle edges); isolated vertices are their own.
std::vector<int> components(const TriMesh& mesh, int& count) {
  std::vector<int> parent(mesh.vertex_count());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 2; ++c) {
      const int a = find(t[c]), b = find(t[c + 1]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<int> label(mesh.vertex_count(), -1), root_label(mesh.vertex_count(), -1);
  count = 0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const int r = find(static_cast<int>(v));
    if (root_label[r] < 0) root_label[r] = count++;
    label[v] = root_label[r];
  }
  return label;
}

void check_skin_and_bones(const TriMesh& skin, const std::vector<SkinBone>& bones, const char* what) {
  if (skin.vertices.empty()) throw InvalidInputError(fmt::format("{}: the skin mesh has no vertices", what));
  if (bones.empty()) throw InvalidInputError(fmt::format("{}: no bones to bind the skin to", what));
  for (std::size_t v = 0; v < skin.vertices.size(); ++v)
    if (!finite(skin.vertices[v]))
      throw InvalidInputError(fmt::format("{}: skin vertex {} is not finite ({}, {}, {})", what, v, skin.vertices[v].x,
                                          skin.vertices[v].y, skin.vertices[v].z));
  const auto n = static_cast<std::int64_t>(skin.vertex_count());
  for (std::size_t f = 0; f < skin.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c)
      if (skin.triangles[f][c] < 0 || skin.triangles[f][c] >= n)
        throw InvalidInputError(fmt::format("{}: skin triangle {} corner {} is vertex {}, outside [0, {})", what, f, c,
                                            skin.triangles[f][c], n));
  for (const SkinBone& b : bones) {
    if (b.joint.empty()) throw InvalidInputError(fmt::format("{}: a bone has no joint name", what));
    if (!finite(b.start) || !finite(b.end))
      throw InvalidInputError(fmt::format("{}: bone of joint '{}' has a non-finite end point", what, b.joint));
  }
}

}  // namespace

SkinBinding bone_heat_weights(const TriMesh& skin, const std::vector<SkinBone>& bones, const BoneHeatOptions& options,
                              std::vector<std::string>* warnings, BoneHeatReport* report) {
  const auto started = Clock::now();
  const char* what = "bone heat weights";
  if (!std::isfinite(options.heat_constant) || options.heat_constant <= 0.0)
    throw ConfigError(fmt::format("{}: heat_constant = {} must be finite and positive", what, options.heat_constant));
  if (!std::isfinite(options.tie_tolerance) || options.tie_tolerance < 0.0 || options.tie_tolerance >= 1.0)
    throw ConfigError(fmt::format("{}: tie_tolerance = {} must be in [0, 1)", what, options.tie_tolerance));
  if (!std::isfinite(options.min_weight) || options.min_weight < 0.0 || options.min_weight >= 0.25)
    throw ConfigError(fmt::format("{}: min_weight = {} must be in [0, 0.25)", what, options.min_weight));
  if (!std::isfinite(options.max_piece_bone_distance_mm))
    throw ConfigError(
        fmt::format("{}: max_piece_bone_distance_mm = {} must be finite", what, options.max_piece_bone_distance_mm));
  check_skin_and_bones(skin, bones, what);
  std::vector<int> bone_joint;
  SkinBinding binding;
  binding.joints = joint_names(bones, bone_joint);
  if (binding.joints.size() > 65535)
    throw InvalidInputError(
        fmt::format("{}: {} joints, more than the 65535 a binding can index", what, binding.joints.size()));
  auto warn = [&](std::string s) {
    if (warnings) warnings->push_back(std::move(s));
  };
  BoneHeatReport rep;
  const std::size_t n = skin.vertex_count(), nb = bones.size();
  rep.vertices = n;

  const MeshLaplacian lap = cotangent_laplacian(skin);
  rep.degenerate_faces = lap.degenerate_faces;
  rep.clamped_faces = lap.clamped_faces;
  if (lap.degenerate_faces > 0)
    warn(fmt::format("{}: {} degenerate (zero-area) skin triangles left out of the Laplacian, e.g. triangle {}", what,
                     lap.degenerate_faces, lap.degenerate_face_indices.front()));
  if (lap.clamped_faces > 0)
    warn(
        fmt::format("{}: {} skin triangles have an angle under 0.006 deg or over 179.994 deg; their cotangents were "
                    "clamped",
                    what, lap.clamped_faces));

  // Where each vertex's visibility segments start: a hair inside the mesh, behind the vertex along its normal,
  // so a segment that leaves the mesh (toward a bone outside it, or along the surface at a silhouette) crosses
  // the triangles around the vertex like any other. Open or flat pieces have no inside: their segments start
  // on the vertex and skip its own triangles.
  int piece_count = 0;
  const std::vector<int> piece = components(skin, piece_count);
  rep.pieces = static_cast<std::size_t>(piece_count);
  std::vector<double> piece_volume(piece_count, 0.0);
  std::vector<glm::dvec3> normal(n, glm::dvec3(0.0));
  std::vector<double> shortest_edge(n, std::numeric_limits<double>::infinity());
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const glm::dvec3& p : skin.vertices) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const double diagonal = glm::length(hi - lo);
  for (const auto& t : skin.triangles) {
    const glm::dvec3 a = skin.vertices[t[0]] - lo, b = skin.vertices[t[1]] - lo, c = skin.vertices[t[2]] - lo;
    const glm::dvec3 face_normal = glm::cross(b - a, c - a);  // length: twice the area
    piece_volume[piece[t[0]]] += glm::dot(a, glm::cross(b, c)) / 6.0;
    for (int k = 0; k < 3; ++k) {
      normal[t[k]] += face_normal;
      const double e = glm::length(skin.vertices[t[k]] - skin.vertices[t[(k + 1) % 3]]);
      if (e > 0.0) {
        shortest_edge[t[k]] = std::min(shortest_edge[t[k]], e);
        shortest_edge[t[(k + 1) % 3]] = std::min(shortest_edge[t[(k + 1) % 3]], e);
      }
    }
  }
  // +1: normals point out of the piece, -1: into it, 0: an open or flat piece.
  std::vector<int> orientation(piece_count, 0);
  for (int c = 0; c < piece_count; ++c)
    if (std::abs(piece_volume[c]) > 1e-9 * diagonal * diagonal * diagonal)
      orientation[c] = piece_volume[c] > 0 ? 1 : -1;
  std::vector<glm::dvec3> segment_start(skin.vertices);
  std::vector<std::int32_t> skip_around(n);
  for (std::size_t v = 0; v < n; ++v) {
    const double len = glm::length(normal[v]);
    const int o = orientation[piece[v]];
    if (o != 0 && len > 0.0 && std::isfinite(shortest_edge[v])) {
      segment_start[v] -= (kInsetFraction * shortest_edge[v] * o / len) * normal[v];
      skip_around[v] = -1;
    } else {
      skip_around[v] = static_cast<std::int32_t>(v);
    }
  }

  // Nearest visible bone per vertex (ties share), the nearest bone when none is visible.
  const SegmentVisibility visibility(skin);
  double mean_edge = 0.0;
  for (const auto& t : skin.triangles)
    for (int k = 0; k < 3; ++k) mean_edge += glm::length(skin.vertices[t[k]] - skin.vertices[t[(k + 1) % 3]]);
  mean_edge = skin.triangles.empty() ? diagonal : mean_edge / (3.0 * static_cast<double>(skin.triangle_count()));
  const double min_distance = std::max(1e-3 * mean_edge, 1e-9);  // a vertex on a bone: H stays finite
  Eigen::VectorXd heat(static_cast<Eigen::Index>(n));
  std::vector<std::vector<std::pair<int, double>>> source(n);  // (bone, share of p)
  std::vector<double> nearest_distance(n);
  std::vector<int> nearest_bone(n);
  std::vector<bool> saw_bone(n, false);
  std::vector<double> dist(nb);
  std::vector<glm::dvec3> closest(nb);
  std::vector<int> by_distance(nb);
  std::vector<std::size_t> fallback_by_joint(binding.joints.size(), 0);
  for (std::size_t v = 0; v < n; ++v) {
    const glm::dvec3 p = skin.vertices[v];
    for (std::size_t b = 0; b < nb; ++b) {
      closest[b] = closest_on_segment(p, bones[b]);
      dist[b] = glm::length(closest[b] - p);
    }
    // Bones in order of distance, sorted only as far as the search goes: the nearest few are usually visible,
    // and the trunk's surface points make the bones many.
    std::iota(by_distance.begin(), by_distance.end(), 0);
    const auto nearer = [&](int a, int b) { return dist[a] < dist[b] || (dist[a] == dist[b] && a < b); };
    std::size_t sorted = 0;
    const auto bone_at = [&](std::size_t k) {
      if (k >= sorted) {
        sorted = k < 16 ? std::min<std::size_t>(16, nb) : nb;
        std::partial_sort(by_distance.begin() + static_cast<std::ptrdiff_t>(k),
                          by_distance.begin() + static_cast<std::ptrdiff_t>(sorted), by_distance.end(), nearer);
      }
      return by_distance[k];
    };
    nearest_bone[v] = bone_at(0);
    nearest_distance[v] = dist[nearest_bone[v]];
    auto visible = [&](int b) {
      const glm::dvec3 dir = closest[b] - p;
      if (glm::length(dir) <= min_distance) return true;  // on the bone
      return visibility.clear(segment_start[v], closest[b], skip_around[v]);
    };
    double d_best = -1.0;
    for (std::size_t k = 0; k < nb; ++k) {
      const int b = bone_at(k);
      if (d_best >= 0.0 && dist[b] > d_best * (1.0 + options.tie_tolerance) + 1e-12) break;
      if (!visible(b)) continue;
      if (d_best < 0.0) d_best = dist[b];
      source[v].emplace_back(b, 1.0);
    }
    if (d_best < 0.0) {
      ++rep.fallback_vertices;
      ++fallback_by_joint[bone_joint[nearest_bone[v]]];
      d_best = nearest_distance[v];
      for (std::size_t k = 0; k < nb; ++k) {
        const int b = bone_at(k);
        if (dist[b] > d_best * (1.0 + options.tie_tolerance) + 1e-12) break;
        source[v].emplace_back(b, 1.0);
      }
    } else {
      saw_bone[v] = true;
    }
    for (auto& s : source[v]) s.second = 1.0 / static_cast<double>(source[v].size());
    heat[static_cast<Eigen::Index>(v)] = options.heat_constant / std::pow(std::max(d_best, min_distance), 2);
  }
  if (rep.fallback_vertices > 0) {
    // Name the joints most of them lie beside: where a bone runs outside the skin or behind a fold.
    std::vector<std::size_t> order(binding.joints.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return fallback_by_joint[a] > fallback_by_joint[b]; });
    std::string beside;
    for (std::size_t k = 0; k < std::min<std::size_t>(3, order.size()) && fallback_by_joint[order[k]] > 0; ++k)
      beside += fmt::format("{}{} beside '{}'", k ? ", " : "", fallback_by_joint[order[k]], binding.joints[order[k]]);
    warn(fmt::format("{}: {} of {} skin vertices see no bone from inside the mesh ({}); the nearest bone heats them",
                     what, rep.fallback_vertices, n, beside));
  }

  // (-C + M H) w_i = M H p_i, factored once.
  double mean_area = 0.0;
  std::size_t with_area = 0;
  for (Eigen::Index v = 0; v < lap.area.size(); ++v)
    if (lap.area[v] > 0.0) mean_area += lap.area[v], ++with_area;
  mean_area = with_area > 0 ? mean_area / static_cast<double>(with_area) : 1.0;
  Eigen::VectorXd mass_heat(static_cast<Eigen::Index>(n));
  for (std::size_t v = 0; v < n; ++v) {
    const auto i = static_cast<Eigen::Index>(v);
    // A vertex outside every triangle (or only in degenerate ones) has no area; the mean stands in, so its
    // row keeps a positive diagonal and it takes its own source's weights.
    mass_heat[i] = (lap.area[i] > 0.0 ? lap.area[i] : mean_area) * heat[i];
  }
  Eigen::SparseMatrix<double> diagonal_heat(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  {
    std::vector<Eigen::Triplet<double>> d;
    d.reserve(n);
    for (Eigen::Index v = 0; v < static_cast<Eigen::Index>(n); ++v) d.emplace_back(v, v, mass_heat[v]);
    diagonal_heat.setFromTriplets(d.begin(), d.end());
  }
  const Eigen::SparseMatrix<double> system = diagonal_heat - lap.cotangent;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  solver.compute(system);
  if (solver.info() != Eigen::Success)
    throw SolverError(fmt::format("{}: factoring the {} x {} bone-heat system failed (Eigen info {})", what, n, n,
                                  static_cast<int>(solver.info())));
  rep.factor_seconds = seconds_since(started);

  const auto solve_started = Clock::now();
  // One solve per joint: the system is linear, so the bones of one joint (a rolled bone's segments, the points
  // of a trunk bone's surface) are solved together with the sum of their sources.
  std::vector<std::vector<float>> dense(binding.joints.size(), std::vector<float>(n, 0.0f));
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(n));
  for (std::size_t j = 0; j < binding.joints.size(); ++j) {
    rhs.setZero();
    bool any = false;
    for (std::size_t v = 0; v < n; ++v)
      for (const auto& [bone, share] : source[v])
        if (bone_joint[static_cast<std::size_t>(bone)] == static_cast<int>(j)) {
          rhs[static_cast<Eigen::Index>(v)] += mass_heat[static_cast<Eigen::Index>(v)] * share;
          any = true;
        }
    if (!any) continue;  // nearest to no vertex: its weights are zero everywhere
    const Eigen::VectorXd w = solver.solve(rhs);
    if (solver.info() != Eigen::Success)
      throw SolverError(fmt::format("{}: the solve for joint '{}' failed", what, binding.joints[j]));
    std::vector<float>& out = dense[j];
    for (std::size_t v = 0; v < n; ++v) out[v] = static_cast<float>(w[static_cast<Eigen::Index>(v)]);
  }
  rep.solve_seconds = seconds_since(solve_started);

  for (std::size_t v : keep_largest(dense, n, static_cast<float>(options.min_weight), binding))
    bind_wholly(binding, v, bone_joint[nearest_bone[v]]);

  // Pieces that reach no bone: bound wholly to the bone nearest to the piece.
  const double reach = options.max_piece_bone_distance_mm > 0.0 ? options.max_piece_bone_distance_mm : 0.1 * diagonal;
  std::vector<double> piece_nearest(piece_count, std::numeric_limits<double>::infinity());
  std::vector<int> piece_bone(piece_count, 0), piece_size(piece_count, 0);
  std::vector<bool> piece_saw(piece_count, false);
  std::vector<glm::dvec3> piece_sum(piece_count, glm::dvec3(0.0));
  for (std::size_t v = 0; v < n; ++v) {
    const int c = piece[v];
    ++piece_size[c];
    piece_sum[c] += skin.vertices[v];
    piece_saw[c] = piece_saw[c] || saw_bone[v];
    if (nearest_distance[v] < piece_nearest[c]) piece_nearest[c] = nearest_distance[v], piece_bone[c] = nearest_bone[v];
  }
  for (int c = 0; c < piece_count; ++c) {
    if (piece_saw[c] && piece_nearest[c] <= reach) continue;
    ++rep.unreached_pieces;
    const glm::dvec3 centroid = piece_sum[c] / static_cast<double>(piece_size[c]);
    const std::string& joint = bones[piece_bone[c]].joint;
    warn(fmt::format(
        "{}: a skin piece of {} vertices around ({:.1f}, {:.1f}, {:.1f}) mm LPS reaches no bone ({}; "
        "nearest bone '{}' at {:.1f} mm, limit {:.1f} mm); it is bound wholly to '{}'",
        what, piece_size[c], centroid.x, centroid.y, centroid.z,
        piece_saw[c] ? "too far" : "no vertex sees one from inside", joint, piece_nearest[c], reach, joint));
    for (std::size_t v = 0; v < n; ++v)
      if (piece[v] == c) bind_wholly(binding, v, bone_joint[piece_bone[c]]);
  }

  std::vector<bool> used(binding.joints.size(), false);
  for (std::size_t v = 0; v < n; ++v)
    for (int k = 0; k < kMaxInfluences; ++k)
      if (binding.weight[v][k] > 0.0f) used[binding.joint_index[v][k]] = true;
  for (std::size_t j = 0; j < used.size(); ++j)
    if (!used[j]) {
      ++rep.joints_without_vertices;
      warn(fmt::format("{}: joint '{}' moves no skin vertex (no vertex kept it among its {} largest weights)", what,
                       binding.joints[j], kMaxInfluences));
    }
  rep.total_seconds = seconds_since(started);
  if (report) *report = rep;
  return binding;
}

SkinBinding nearest_bone_weights(const TriMesh& skin, const std::vector<SkinBone>& bones) {
  check_skin_and_bones(skin, bones, "nearest bone weights");
  std::vector<int> bone_joint;
  SkinBinding binding;
  binding.joints = joint_names(bones, bone_joint);
  binding.joint_index.assign(skin.vertex_count(), {});
  binding.weight.assign(skin.vertex_count(), {});
  for (std::size_t v = 0; v < skin.vertex_count(); ++v) {
    double best = std::numeric_limits<double>::infinity();
    int nearest = 0;
    for (std::size_t b = 0; b < bones.size(); ++b) {
      const double d = glm::length(closest_on_segment(skin.vertices[v], bones[b]) - skin.vertices[v]);
      if (d < best) best = d, nearest = static_cast<int>(b);
    }
    bind_wholly(binding, v, bone_joint[nearest]);
  }
  return binding;
}

SkinBinding binding_from_dense(const std::vector<std::string>& joints,
                               const std::vector<std::vector<float>>& per_joint_weights) {
  const char* what = "painted skin weights";
  if (joints.empty()) throw InvalidInputError(fmt::format("{}: no joints", what));
  if (joints.size() > 65535)
    throw InvalidInputError(fmt::format("{}: {} joints, more than the 65535 a binding can index", what, joints.size()));
  if (per_joint_weights.size() != joints.size())
    throw InvalidInputError(
        fmt::format("{}: {} joint names but {} weight arrays", what, joints.size(), per_joint_weights.size()));
  const std::size_t n = per_joint_weights[0].size();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    if (joints[j].empty()) throw InvalidInputError(fmt::format("{}: joint {} has an empty name", what, j));
    for (std::size_t k = 0; k < j; ++k)
      if (joints[k] == joints[j])
        throw InvalidInputError(
            fmt::format("{}: joint '{}' is listed twice (arrays {} and {})", what, joints[j], k, j));
    if (per_joint_weights[j].size() != n)
      throw InvalidInputError(fmt::format("{}: joint '{}' has weights for {} vertices, joint '{}' for {}", what,
                                          joints[j], per_joint_weights[j].size(), joints[0], n));
    for (std::size_t v = 0; v < n; ++v) {
      const float w = per_joint_weights[j][v];
      if (!std::isfinite(w) || w < 0.0f)
        throw InvalidInputError(fmt::format("{}: joint '{}' vertex {} has weight {}; weights must be finite and >= 0",
                                            what, joints[j], v, w));
    }
  }
  SkinBinding binding;
  binding.joints = joints;
  const std::vector<std::size_t> empty = keep_largest(per_joint_weights, n, 0.0f, binding);
  if (!empty.empty())
    throw InvalidInputError(
        fmt::format("{}: vertex {} has weight 0 for every joint ({} such vertices); each vertex "
                    "needs a positive weight",
                    what, empty.front(), empty.size()));
  return binding;
}

}  // namespace ivorybill::motion
