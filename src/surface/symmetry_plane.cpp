#include "surface/symmetry_plane.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "surface/mirror_mesh.h"

namespace ivorybill::surface {
namespace {

using glm::dvec3;
constexpr double pi = 3.14159265358979323846;

// The residual of one sample: its reflection across the plane dot(n, x) = d (centred coordinates, n kept
// unit by the sphere manifold), measured along the surface normal m at the reflection's current closest
// point c. Point-to-plane rather than point-to-point (Chen & Medioni 1992): the mirrored point may slide
// along the surface, which a tessellation of different vertex positions on the two sides needs, and
// ICP then converges in a few rounds.
struct MirrorPointToPlane {
  dvec3 p, c, m;
  template <class T>
  bool operator()(const T* n, const T* d, T* r) const {
    const T s = n[0] * p.x + n[1] * p.y + n[2] * p.z - d[0];
    const T q0 = p.x - 2.0 * s * n[0], q1 = p.y - 2.0 * s * n[1], q2 = p.z - 2.0 * s * n[2];
    r[0] = m.x * (q0 - c.x) + m.y * (q1 - c.y) + m.z * (q2 - c.z);
    return true;
  }
};

struct Match {
  dvec3 c, m;  // closest point (centred) and the surface normal there
};

dvec3 reflect(const dvec3& p, const dvec3& n, double d) { return p - 2.0 * (glm::dot(n, p) - d) * n; }

}  // namespace

std::string SymmetryPlaneOptions::validate() const {
  if (max_iterations < 1) return fmt::format("max_iterations {} must be >= 1", max_iterations);
  if (!(robust_loss_scale_mm > 0.0)) return fmt::format("robust_loss_scale_mm {} must be > 0", robust_loss_scale_mm);
  if (max_points < 100) return fmt::format("max_points {} must be >= 100", max_points);
  if (!(max_median_residual_fraction > 0.0))
    return fmt::format("max_median_residual_fraction {} must be > 0", max_median_residual_fraction);
  if (!(min_candidate_contrast >= 1.0))
    return fmt::format("min_candidate_contrast {} must be >= 1", min_candidate_contrast);
  if (!(convergence_angle_rad >= 0.0) || !(convergence_offset_mm >= 0.0)) return "convergence tolerances must be >= 0";
  if (!(voxel_size_mm > 0.0)) return fmt::format("voxel_size_mm {} must be > 0", voxel_size_mm);
  return "";
}

nlohmann::json SymmetryPlaneResult::to_json() const {
  nlohmann::json asym = nlohmann::json::array();
  for (const auto& a : asymmetry) asym.push_back(a.to_json());
  return {{"plane",
           {{"normal", {plane.normal.x, plane.normal.y, plane.normal.z}},
            {"point_mm", {plane.point.x, plane.point.y, plane.point.z}},
            {"offset_mm", plane.offset()},
            {"frame", "LPS"},
            {"positive_side", "+x (LPS left)"}}},
          {"rms_residual_mm", rms_residual_mm},
          {"median_abs_residual_mm", median_abs_residual_mm},
          {"robust_rms_residual_mm", robust_rms_residual_mm},
          {"inlier_fraction", inlier_fraction},
          {"iterations", iterations},
          {"samples", samples},
          {"start_axis", start_axis},
          {"candidate_fit_mm", candidate_fit_mm},
          {"start_to_final_deg", start_to_final_deg},
          {"asymmetry", asym}};
}

double plane_angle_deg(const Plane& a, const Plane& b) {
  const double c = std::abs(glm::dot(glm::normalize(a.normal), glm::normalize(b.normal)));
  return std::acos(std::min(1.0, c)) * 180.0 / pi;
}

double plane_offset_mm(const Plane& a, const Plane& b) {
  return std::abs(Plane{glm::normalize(a.normal), a.point}.signed_distance(b.point));
}

SymmetryPlaneResult fit_symmetry_plane(const TriMesh& mesh, const SymmetryPlaneOptions& options,
                                       const ProgressCallback& progress) {
  return fit_symmetry_plane(std::vector<const TriMesh*>{&mesh}, options, progress);
}

namespace {

// All the meshes as one (null ones left out).
TriMesh merged_mesh(const std::vector<const TriMesh*>& meshes) {
  TriMesh all;
  for (const TriMesh* m : meshes) {
    if (!m) continue;
    const auto offset = static_cast<std::int32_t>(all.vertices.size());
    all.vertices.insert(all.vertices.end(), m->vertices.begin(), m->vertices.end());
    for (auto t : m->triangles) all.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
  return all;
}

// The surface's area-weighted centroid and principal axes (of its triangle centroids), and the diagonal
// of its bounding box.
struct SurfaceShape {
  dvec3 centroid{0.0};
  double diagonal = 0.0;
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns, ascending variance
};

// InvalidInputError for a surface of no area, SolverError for a flat one (no plane can be told apart).
SurfaceShape surface_shape(const TriMesh& all) {
  SurfaceShape shape;
  double area = 0.0;
  dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const auto& t : all.triangles) {
    const dvec3 &a = all.vertices[t[0]], &b = all.vertices[t[1]], &c = all.vertices[t[2]];
    const double w = 0.5 * glm::length(glm::cross(b - a, c - a));
    area += w;
    shape.centroid += w * (a + b + c) / 3.0;
    for (const dvec3* v : {&a, &b, &c}) lo = glm::min(lo, *v), hi = glm::max(hi, *v);
  }
  if (!(area > 0.0) || !std::isfinite(area)) throw InvalidInputError("symmetry plane: the meshes have zero area");
  shape.centroid /= area;
  shape.diagonal = glm::length(hi - lo);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& t : all.triangles) {
    const dvec3 &a = all.vertices[t[0]], &b = all.vertices[t[1]], &c = all.vertices[t[2]];
    const double w = 0.5 * glm::length(glm::cross(b - a, c - a));
    const dvec3 x = (a + b + c) / 3.0 - shape.centroid;
    const Eigen::Vector3d e(x.x, x.y, x.z);
    cov += w * e * e.transpose();
  }
  cov /= area;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  if (!(lambda(0) > 1e-8 * lambda(2)))
    throw SolverError(fmt::format(
        "symmetry plane: the surface is flat or degenerate (principal variances {:.3g}, {:.3g}, {:.3g} mm^2); no "
        "bilateral plane can be told apart",
        lambda(2), lambda(1), lambda(0)));
  shape.axes = eig.eigenvectors();
  return shape;
}

// Evenly strided vertices, centred; InvalidInputError when there are too few to fit a plane.
std::vector<dvec3> centred_samples(const TriMesh& all, const dvec3& centroid, int max_points) {
  const std::size_t stride = std::max<std::size_t>(1, all.vertices.size() / static_cast<std::size_t>(max_points));
  std::vector<dvec3> samples;
  for (std::size_t v = 0; v < all.vertices.size(); v += stride) samples.push_back(all.vertices[v] - centroid);
  if (samples.size() < 30)
    throw InvalidInputError(
        fmt::format("symmetry plane: {} vertices are too few to fit a plane (30 or more)", samples.size()));
  return samples;
}

dvec3 to_dvec3(const Eigen::Vector3d& e) { return dvec3(e(0), e(1), e(2)); }

// A plane refined from one principal axis, and its residuals.
struct Refined {
  dvec3 start{0.0}, normal{0.0};
  double offset = 0.0, median = 0.0, rms = 0.0, robust_rms = 0.0, inlier_fraction = 0.0;
  int iterations = 0, axis = 0;
};

// The samples of a surface (centred) and the matches of their mirror images on it: the mirror fits of
// planes through the centroid and the ICP refinement of a plane.
class MirrorFit {
 public:
  MirrorFit(const MeshDistanceField& field, std::vector<dvec3> samples, const dvec3& centroid,
            const SymmetryPlaneOptions& options, const ProgressCallback& progress)
      : field_(field),
        samples_(std::move(samples)),
        centroid_(centroid),
        options_(options),
        progress_(progress),
        match_(samples_.size()),
        residual_(samples_.size()),
        loss_(options.robust_loss_scale_mm) {}

  std::size_t size() const { return samples_.size(); }
  // Distances of the samples reflected across the plane through the centroid with normal n to the surface.
  std::vector<double> mirror_distances(const dvec3& n) const;
  // ICP from the plane through the centroid with normal start, reporting progress from p0 to p1.
  Refined refine(int axis, const dvec3& start, double p0, double p1);

 private:
  void find_matches(const dvec3& n, double d);
  void solve_round(double* n, double* d);
  void summarise_residuals(Refined& f) const;

  const MeshDistanceField& field_;
  const std::vector<dvec3> samples_;
  const dvec3 centroid_;
  const SymmetryPlaneOptions& options_;
  const ProgressCallback& progress_;
  std::vector<Match> match_;
  std::vector<double> residual_;
  ceres::CauchyLoss loss_;
};

std::vector<double> MirrorFit::mirror_distances(const dvec3& n) const {
  std::vector<double> dist(samples_.size());
  tbb::parallel_for(std::size_t{0}, samples_.size(), [&](std::size_t i) {
    dist[i] = field_.unsigned_distance(reflect(samples_[i], n, 0.0) + centroid_);
  });
  return dist;
}

// Closest points of the reflections under (n, d), and their point-to-plane residuals.
void MirrorFit::find_matches(const dvec3& n, double d) {
  tbb::parallel_for(std::size_t{0}, samples_.size(), [&](std::size_t i) {
    const dvec3 q = reflect(samples_[i], n, d);
    const auto c = field_.closest(q + centroid_);
    match_[i] = {c.point - centroid_, field_.face_normal(c.triangle)};
    residual_[i] = glm::dot(match_[i].m, q - match_[i].c);
  });
}

// The Ceres solve of one round's matches for the plane (n, d), in place.
void MirrorFit::solve_round(double* n, double* d) {
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    if (glm::dot(match_[i].m, match_[i].m) == 0.0) continue;  // degenerate triangle: no normal
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MirrorPointToPlane, 1, 3, 1>(
                                 new MirrorPointToPlane{samples_[i], match_[i].c, match_[i].m}),
                             &loss_, n, d);
  }
  problem.SetManifold(n, new ceres::SphereManifold<3>());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 20;
  so.num_threads = 2;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw SolverError("symmetry plane: the Ceres fit failed: " + summary.message);
}

Refined MirrorFit::refine(int axis, const dvec3& start, double p0, double p1) {
  Refined f;
  f.axis = axis;
  double n[3] = {start.x, start.y, start.z}, d[1] = {0.0};
  f.start = dvec3(n[0], n[1], n[2]);
  for (int it = 0; it < options_.max_iterations; ++it) {
    report_progress(progress_, "symmetry plane", p0 + (p1 - p0) * it / options_.max_iterations);
    const dvec3 n_old(n[0], n[1], n[2]);
    const double d_old = d[0];
    find_matches(n_old, d_old);
    solve_round(n, d);
    f.iterations = it + 1;
    const dvec3 n_new = glm::normalize(dvec3(n[0], n[1], n[2]));
    const double turned = std::acos(std::min(1.0, glm::dot(n_new, n_old)));
    if (turned <= options_.convergence_angle_rad && std::abs(d[0] - d_old) <= options_.convergence_offset_mm) break;
  }
  f.normal = glm::normalize(dvec3(n[0], n[1], n[2]));
  f.offset = d[0];
  find_matches(f.normal, f.offset);
  summarise_residuals(f);
  return f;
}

// Median |residual|, RMS, and RMS and fraction of the residuals within 3 loss scales (the last matches).
void MirrorFit::summarise_residuals(Refined& f) const {
  const std::size_t ns = samples_.size();
  std::vector<double> abs_r(ns);
  double sum2 = 0.0, in2 = 0.0;
  std::size_t inliers = 0;
  for (std::size_t i = 0; i < ns; ++i) {
    abs_r[i] = std::abs(residual_[i]);
    sum2 += residual_[i] * residual_[i];
    if (abs_r[i] <= 3.0 * options_.robust_loss_scale_mm) in2 += residual_[i] * residual_[i], ++inliers;
  }
  std::nth_element(abs_r.begin(), abs_r.begin() + ns / 2, abs_r.end());
  f.median = abs_r[ns / 2];
  f.rms = std::sqrt(sum2 / static_cast<double>(ns));
  f.robust_rms = inliers ? std::sqrt(in2 / static_cast<double>(inliers)) : 0.0;
  f.inlier_fraction = static_cast<double>(inliers) / static_cast<double>(ns);
}

// The principal planes through the centroid, best mirror fit (mean distance of the reflected samples)
// first, as (fit, axis) with axis 0 the largest variance; candidate_fit_mm gets each axis's fit.
std::array<std::pair<double, int>, 3> rank_principal_planes(const MirrorFit& fit, const SurfaceShape& shape,
                                                            std::array<double, 3>& candidate_fit_mm) {
  std::array<std::pair<double, int>, 3> fits;
  for (int k = 0; k < 3; ++k) {
    const std::vector<double> dist = fit.mirror_distances(to_dvec3(shape.axes.col(2 - k)));
    candidate_fit_mm[k] = std::accumulate(dist.begin(), dist.end(), 0.0) / static_cast<double>(fit.size());
    fits[k] = {candidate_fit_mm[k], k};
  }
  std::sort(fits.begin(), fits.end());
  return fits;
}

// Refines from the best principal plane, and from the others too when they start nearly as well; best
// (lowest median residual) first.
std::vector<Refined> refine_candidates(MirrorFit& fit, const SurfaceShape& shape,
                                       const std::array<std::pair<double, int>, 3>& fits,
                                       const SymmetryPlaneOptions& options) {
  int starts = 1;
  while (starts < 3 &&
         fits[starts].first < options.min_candidate_contrast * std::max(fits[0].first, 1e-9 * shape.diagonal))
    ++starts;
  std::vector<Refined> refined;
  for (int k = 0; k < starts; ++k) {
    const int axis = fits[k].second;
    refined.push_back(
        fit.refine(axis, to_dvec3(shape.axes.col(2 - axis)), 0.1 + 0.6 * k / starts, 0.1 + 0.6 * (k + 1) / starts));
  }
  std::sort(refined.begin(), refined.end(), [](const Refined& a, const Refined& b) { return a.median < b.median; });
  return refined;
}

// SolverError unless the best refined plane fits within the limit and no second distinct one does (a
// sphere or a box has several mirror planes).
void check_single_plane(const std::vector<Refined>& refined, double limit, double diagonal,
                        const SymmetryPlaneOptions& options) {
  const Refined& best = refined.front();
  if (!(best.median <= limit))
    throw SolverError(
        fmt::format("symmetry plane: no detectable bilateral symmetry: the best mirror plane leaves a median residual "
                    "of {:.3g} mm, "
                    "above the limit {:.3g} mm ({} of the {:.1f} mm bounding-box diagonal)",
                    best.median, limit, options.max_median_residual_fraction, diagonal));
  for (std::size_t k = 1; k < refined.size(); ++k)
    if (refined[k].median <= limit && std::abs(glm::dot(refined[k].normal, best.normal)) < std::cos(5.0 * pi / 180.0))
      throw SolverError(
          fmt::format("symmetry plane: ambiguous: {} distinct mirror planes fit (median residuals {:.3g} and {:.3g} "
                      "mm, limit {:.3g} "
                      "mm; a sphere or a box has several), so the bilateral plane cannot be told apart",
                      refined.size(), best.median, refined[k].median, limit));
}

// SolverError when a plane through the centroid at right angles to the best one fits too (a sphere or a
// shape of revolution has many mirror planes; the refinement may have started from only one).
void check_no_perpendicular_plane(const MirrorFit& fit, const SurfaceShape& shape, const dvec3& best_normal,
                                  double limit) {
  const std::size_t ns = fit.size();
  for (int k = 0; k < 3; ++k) {
    const dvec3 e = to_dvec3(shape.axes.col(k));
    dvec3 other = e - glm::dot(e, best_normal) * best_normal;
    if (glm::length(other) < 0.5) continue;  // (nearly) the best normal itself
    other = glm::normalize(other);
    std::vector<double> dist = fit.mirror_distances(other);
    std::nth_element(dist.begin(), dist.begin() + ns / 2, dist.end());
    if (dist[ns / 2] <= limit)
      throw SolverError(
          fmt::format("symmetry plane: ambiguous: a plane at right angles to the best one fits too (median mirror "
                      "distance {:.3g} mm, "
                      "limit {:.3g} mm; a sphere or a shape of revolution has many mirror planes), so the bilateral "
                      "plane cannot be "
                      "told apart",
                      dist[ns / 2], limit));
  }
}

// Per input mesh: the distance of each vertex to the mesh mirrored across the plane (empty for a null
// or empty mesh).
std::vector<MeshDistanceResult> asymmetry(const std::vector<const TriMesh*>& meshes, const Plane& plane,
                                          const SymmetryPlaneOptions& options, const ProgressCallback& progress) {
  std::vector<MeshDistanceResult> out;
  MeshDistanceOptions mo;
  mo.voxel_size_mm = options.voxel_size_mm;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    if (!meshes[k] || meshes[k]->empty()) {
      out.emplace_back();
      continue;
    }
    out.push_back(mesh_distance(*meshes[k], reflect_mesh(*meshes[k], plane), mo));
    report_progress(progress, "symmetry plane", 0.75 + 0.25 * (k + 1) / meshes.size());
  }
  return out;
}

}  // namespace

SymmetryPlaneResult fit_symmetry_plane(const std::vector<const TriMesh*>& meshes, const SymmetryPlaneOptions& options,
                                       const ProgressCallback& progress) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("symmetry plane: " + e);
  const TriMesh all = merged_mesh(meshes);
  if (all.empty()) throw InvalidInputError("symmetry plane: the meshes have no triangles");
  report_progress(progress, "symmetry plane", 0.0);
  const MeshDistanceField field(all);  // also checks the indices
  const SurfaceShape shape = surface_shape(all);
  MirrorFit fit(field, centred_samples(all, shape.centroid, options.max_points), shape.centroid, options, progress);

  SymmetryPlaneResult r;
  r.samples = static_cast<int>(fit.size());
  // Start: the principal axis whose mirror fits best; the others too when nearly as good, and a second
  // distinct plane that also passes makes the answer ambiguous.
  const std::array<std::pair<double, int>, 3> fits = rank_principal_planes(fit, shape, r.candidate_fit_mm);
  const std::vector<Refined> refined = refine_candidates(fit, shape, fits, options);
  const double limit = options.max_median_residual_fraction * shape.diagonal;
  check_single_plane(refined, limit, shape.diagonal, options);
  const Refined& best = refined.front();
  check_no_perpendicular_plane(fit, shape, best.normal, limit);
  report_progress(progress, "symmetry plane", 0.7);

  r.start_axis = best.axis;
  r.iterations = best.iterations;
  r.median_abs_residual_mm = best.median;
  r.rms_residual_mm = best.rms;
  r.robust_rms_residual_mm = best.robust_rms;
  r.inlier_fraction = best.inlier_fraction;
  r.start_to_final_deg = std::acos(std::min(1.0, std::abs(glm::dot(best.normal, best.start)))) * 180.0 / pi;
  dvec3 normal = best.normal;
  double offset = best.offset;
  if (normal.x < 0.0) normal = -normal, offset = -offset;  // toward +x, the LPS left
  r.plane = {normal, shape.centroid + offset * normal};
  report_progress(progress, "symmetry plane", 0.75);

  if (options.compute_asymmetry) r.asymmetry = asymmetry(meshes, r.plane, options, progress);
  report_progress(progress, "symmetry plane", 1.0);
  return r;
}

}  // namespace ivorybill::surface
