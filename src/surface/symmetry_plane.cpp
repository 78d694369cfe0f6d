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
// Pairs whose surface normals differ by more than 45 deg are rejected (Rusinkiewicz & Levoy 2001,
// "Efficient variants of the ICP algorithm", 3DIM): a mirrored point on the wrong face of a thin sheet,
// or on an unrelated surface it happens to come close to, is no evidence of symmetry.
const double kNormalAgreement = std::cos(pi / 4.0);
// A plane more than this far from the best one is a different plane (ambiguity); candidates closer than
// kSameCandidateDeg after the pattern search are the same start.
constexpr double kDistinctPlaneDeg = 15.0;
constexpr double kSameCandidateDeg = 2.0;
// Starts: the best kRefinedStarts of the scored normals that lie kStartSeparationDeg apart, from
// kSphereDirections directions over the hemisphere and the principal axes; the pattern search starts with
// steps of kSearchStartDeg and kSearchOffsetFraction of the diagonal and stops below kSearchStopDeg.
// Eight: with one wing raised 70 deg, the start score (best third of the samples) can rank the true plane's start
// below four others. On the sample phantom with the humerus's metaphysis (2026-12-25, not yet in the phantom) the
// best of four ended 35 deg off; eight found the plane. The symmetry stage takes 2.9 s on the bundled sample
// instead of 2.5 s, its plane unchanged.
constexpr int kRefinedStarts = 8;
constexpr double kStartSeparationDeg = 15.0;
// The start score is the mean mirror distance of the best third of the samples (by weight): a least-
// trimmed-squares-like score (Rousseeuw 1984, "Least median of squares regression", JASA 79) that a plane
// can win while two thirds of the surface (both wings of a bird with one wing moved, and more) disagree.
constexpr double kScoreShare = 1.0 / 3.0;
constexpr int kSphereDirections = 96, kOffsetsPerNormal = 3;
constexpr double kSearchStartDeg = 8.0, kSearchOffsetFraction = 0.02, kSearchStopDeg = 1.0;
// Sample sets: all samples for the final refinement, a subset for the candidates' refinements and the
// stability restarts, a smaller one for scoring the starts.
constexpr std::size_t kRefineSamples = 4000, kStabilitySamples = 2000, kScoreSamples = 1000;
// Rounds of the candidates' refinements and of the stability restarts at most (the winner gets max_iterations).
constexpr int kCandidateRounds = 15;
// The ICP's inlier distance starts at 3 robust standard deviations (1.4826 MAD) of the mirror distances,
// at most kMaxStartDistanceFraction of the diagonal, and shrinks by kThresholdShrink each round to the
// inlier distance (a dynamic threshold as in Zhang 1994, "Iterative point matching for registration of
// free-form curves and surfaces", IJCV 13(2)).
constexpr double kMaxStartDistanceFraction = 0.05, kThresholdShrink = 0.6;
// The pattern search leaves a candidate within about a degree: its ICP starts at most this many inlier
// distances wide; a refined plane starts at the inlier distance.
constexpr double kCandidateStartInliers = 4.0;
// Restarts kHopDeg away may find a plane with more inliers; one that gains more than kHopGain of the
// samples replaces the fit, kMaxHops times at most.
constexpr double kHopDeg = 8.0, kHopGain = 0.01;
constexpr int kMaxHops = 3;

// The residual of one sample: its reflection across the plane dot(n, x) = d (centred coordinates, n kept
// unit by the sphere manifold), measured along the surface normal m at the reflection's current closest
// point c. Point-to-plane rather than point-to-point (Chen & Medioni 1992): the mirrored point may slide
// along the surface, which a tessellation of different vertex positions on the two sides needs, and
// ICP then converges in a few rounds.
struct MirrorPointToPlane {
  dvec3 p, c, m;
  double scale = 1.0;  // sqrt of the sample's weight
  template <class T>
  bool operator()(const T* n, const T* d, T* r) const {
    const T s = n[0] * p.x + n[1] * p.y + n[2] * p.z - d[0];
    const T q0 = p.x - 2.0 * s * n[0], q1 = p.y - 2.0 * s * n[1], q2 = p.z - 2.0 * s * n[2];
    r[0] = scale * (m.x * (q0 - c.x) + m.y * (q1 - c.y) + m.z * (q2 - c.z));
    return true;
  }
};

dvec3 reflect(const dvec3& p, const dvec3& n, double d) { return p - 2.0 * (glm::dot(n, p) - d) * n; }
dvec3 reflect_direction(const dvec3& v, const dvec3& n) { return v - 2.0 * glm::dot(n, v) * n; }
dvec3 to_dvec3(const Eigen::Vector3d& e) { return dvec3(e(0), e(1), e(2)); }
double angle_deg(const dvec3& a, const dvec3& b) {
  return std::acos(std::min(1.0, std::abs(glm::dot(a, b)))) * 180.0 / pi;
}

// Two unit vectors at right angles to n and to each other.
std::pair<dvec3, dvec3> tangent_basis(const dvec3& n) {
  const dvec3 helper = std::abs(n.x) < 0.6 ? dvec3(1, 0, 0) : std::abs(n.y) < 0.6 ? dvec3(0, 1, 0) : dvec3(0, 0, 1);
  const dvec3 t1 = glm::normalize(glm::cross(n, helper));
  return {t1, glm::cross(n, t1)};
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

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

// A sample vertex, centred, with its area-weighted vertex normal (0 where it has no area).
struct Sample {
  dvec3 p, normal;
  double weight = 1.0;  // centrality: 1 within the central half, falling as (R / r)^2 beyond
};
using Samples = std::vector<Sample>;

// Area-weighted vertex normals, unit (0 where a vertex has no area). Isosurfaces have sliver triangles
// whose own normals are far off the surface's; the vertex normals average them out.
std::vector<dvec3> vertex_normals(const TriMesh& all) {
  std::vector<dvec3> normal(all.vertices.size(), dvec3(0.0));
  for (const auto& t : all.triangles) {
    const dvec3 n = glm::cross(all.vertices[t[1]] - all.vertices[t[0]], all.vertices[t[2]] - all.vertices[t[0]]);
    for (auto i : t) normal[i] += n;
  }
  for (dvec3& n : normal) {
    const double l = glm::length(n);
    n = l > 0.0 ? n / l : dvec3(0.0);
  }
  return normal;
}

// Points spread evenly by area (as many as the mesh has vertices, at most max_points): the cumulative
// area split into equal steps, each point placed inside its triangle by the R2 low-discrepancy sequence
// (Roberts 2018, "The unreasonable effectiveness of quasirandom sequences"), with the vertex normals
// interpolated there. By area, not by vertex, so that a part meshed more finely (a decimated mesh, parts
// of different resolution) does not weigh more. InvalidInputError when there are too few to fit a plane.
Samples centred_samples(const TriMesh& all, const std::vector<dvec3>& normal, const dvec3& centroid, int max_points) {
  if (all.vertices.size() < 30)
    throw InvalidInputError(
        fmt::format("symmetry plane: {} vertices are too few to fit a plane (30 or more)", all.vertices.size()));
  std::vector<double> cumulative(all.triangles.size());
  double total = 0.0;
  for (std::size_t t = 0; t < all.triangles.size(); ++t) {
    const auto& f = all.triangles[t];
    total +=
        0.5 * glm::length(glm::cross(all.vertices[f[1]] - all.vertices[f[0]], all.vertices[f[2]] - all.vertices[f[0]]));
    cumulative[t] = total;
  }
  const std::size_t count = std::min(all.vertices.size(), static_cast<std::size_t>(max_points));
  constexpr double a1 = 0.7548776662466927, a2 = 0.5698402909980532;  // 1/g, 1/g^2, g the plastic number
  Samples samples;
  samples.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double target = (static_cast<double>(k) + 0.5) / static_cast<double>(count) * total;
    const auto t =
        static_cast<std::size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin());
    const auto& f = all.triangles[std::min(t, all.triangles.size() - 1)];
    double a = std::fmod(0.5 + a1 * static_cast<double>(k), 1.0), b = std::fmod(0.5 + a2 * static_cast<double>(k), 1.0);
    if (a + b > 1.0) a = 1.0 - a, b = 1.0 - b;
    const dvec3 &p0 = all.vertices[f[0]], &p1 = all.vertices[f[1]], &p2 = all.vertices[f[2]];
    dvec3 n = (1.0 - a - b) * normal[f[0]] + a * normal[f[1]] + b * normal[f[2]];
    if (glm::length(n) < 1e-6) n = glm::cross(p1 - p0, p2 - p0);
    const double l = glm::length(n);
    samples.push_back({p0 + a * (p1 - p0) + b * (p2 - p0) - centroid, l > 0.0 ? n / l : dvec3(0.0)});
  }
  return samples;
}

Samples strided_subset(const Samples& all, std::size_t count) {
  if (all.size() <= count) return all;
  Samples out;
  const double step = static_cast<double>(all.size()) / static_cast<double>(count);
  for (std::size_t k = 0; k < count; ++k) out.push_back(all[static_cast<std::size_t>(k * step)]);
  return out;
}

// The samples within the median distance of a centre, which is moved once to their mean: the central
// half of the surface (body and head), whose principal axes are not pulled by the wings' lever arm.
std::vector<char> central_half(const Samples& s, dvec3 centre, bool recentre) {
  std::vector<char> inside(s.size(), 0);
  for (int pass = 0; pass < (recentre ? 2 : 1); ++pass) {
    std::vector<double> r(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) r[i] = glm::distance(s[i].p, centre);
    const double radius = median_of(r);
    dvec3 sum(0.0);
    std::size_t n = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      inside[i] = r[i] <= radius;
      if (inside[i]) sum += s[i].p, ++n;
    }
    centre = sum / static_cast<double>(std::max<std::size_t>(n, 1));
  }
  return inside;
}

// Weights that let the body and head dominate: 1 within the central half of the samples (about the
// centre of that half), (R / r)^2 beyond, R its radius: a wing tip three radii out counts a ninth.
Samples with_centrality(Samples s) {
  const std::vector<char> central = central_half(s, dvec3(0.0), true);
  dvec3 centre(0.0);
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (central[i]) centre += s[i].p, ++n;
  centre /= static_cast<double>(std::max<std::size_t>(n, 1));
  std::vector<double> r(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) r[i] = glm::distance(s[i].p, centre);
  const double radius = median_of(r);
  for (std::size_t i = 0; i < s.size(); ++i)
    s[i].weight = r[i] > radius && radius > 0.0 ? (radius / r[i]) * (radius / r[i]) : 1.0;
  return s;
}

// The plane dot(n, x) = d in centred coordinates.
struct PlaneState {
  dvec3 n{1.0, 0.0, 0.0};
  double d = 0.0;
};

// Mirror pairs: each sample's reflection, its closest point on the surface and how well they agree.
struct Pair {
  dvec3 c{0.0}, m{0.0};   // closest point (centred) and the surface normal there
  double distance = 0.0;  // point-to-point, mm
  double residual = 0.0;  // point-to-plane along m, mm
  bool agrees = false;    // the mirrored sample's normal and m within 45 deg
};

struct FitUnits {
  double voxel = 1.0;        // mm
  double inlier_mm = 2.0;    // inlier distance
  double loss_scale = 1.0;   // mm
  double max_start_mm = 10;  // first ICP threshold at most
};

double support_of(const Samples& s, const std::vector<Pair>& pairs, double inlier_mm) {
  double in = 0.0, total = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    total += s[i].weight;
    if (pairs[i].agrees && pairs[i].distance <= inlier_mm) {
      const double t = pairs[i].distance / inlier_mm;
      in += s[i].weight * (1.0 - t * t);
    }
  }
  return total > 0.0 ? in / total : 0.0;
}

class MirrorMatcher {
 public:
  MirrorMatcher(const MeshDistanceField& field, const TriMesh& mesh, const std::vector<dvec3>& vertex_normal,
                const dvec3& centroid)
      : field_(field), mesh_(mesh), vertex_normal_(vertex_normal), centroid_(centroid) {}

  // The surface normal at a point of a triangle: the vertex normals interpolated (barycentric), the
  // triangle's own normal where they cancel.
  dvec3 normal_at(std::int32_t triangle, const dvec3& x) const {
    const auto& t = mesh_.triangles[triangle];
    const dvec3 &a = mesh_.vertices[t[0]], &b = mesh_.vertices[t[1]], &c = mesh_.vertices[t[2]];
    const dvec3 ab = b - a, ac = c - a, ax = x - a;
    const double d00 = glm::dot(ab, ab), d01 = glm::dot(ab, ac), d11 = glm::dot(ac, ac);
    const double d20 = glm::dot(ax, ab), d21 = glm::dot(ax, ac), den = d00 * d11 - d01 * d01;
    double v = 1.0 / 3.0, w = 1.0 / 3.0;
    if (den > 0.0)
      v = std::clamp((d11 * d20 - d01 * d21) / den, 0.0, 1.0), w = std::clamp((d00 * d21 - d01 * d20) / den, 0.0, 1.0);
    const dvec3 n =
        std::max(0.0, 1.0 - v - w) * vertex_normal_[t[0]] + v * vertex_normal_[t[1]] + w * vertex_normal_[t[2]];
    const double l = glm::length(n);
    return l > 1e-6 ? n / l : field_.face_normal(triangle);
  }

  // Pairs farther than `bound` (mm) are not looked for: distance = bound, no normal, not agreeing.
  void match(const Samples& s, const PlaneState& plane, std::vector<Pair>& out,
             double bound = std::numeric_limits<double>::infinity()) const {
    out.resize(s.size());
    tbb::parallel_for(std::size_t{0}, s.size(), [&](std::size_t i) {
      const dvec3 q = reflect(s[i].p, plane.n, plane.d);
      const auto c = field_.closest_within(q + centroid_, bound);
      Pair& p = out[i];
      p.distance = c.distance_mm;
      if (c.triangle < 0) {
        p = Pair{};
        p.distance = bound;
        return;
      }
      p.c = c.point - centroid_;
      p.m = normal_at(c.triangle, c.point);
      p.residual = glm::dot(p.m, q - p.c);
      p.agrees = glm::dot(reflect_direction(s[i].normal, plane.n), p.m) >= kNormalAgreement;
    });
  }

  // The start score: the mean mirror distance of the better half of the samples, mm (each at most `cap`).
  // Weighted by centrality: the mean over the best kScoreShare of the weight.
  double lower_half_mean(const Samples& s, const PlaneState& plane, double cap) const {
    std::vector<std::pair<double, double>> dist(s.size());  // distance, weight
    tbb::parallel_for(std::size_t{0}, s.size(), [&](std::size_t i) {
      dist[i] = {field_.closest_within(reflect(s[i].p, plane.n, plane.d) + centroid_, cap).distance_mm, s[i].weight};
    });
    std::sort(dist.begin(), dist.end());
    double total = 0.0;
    for (const auto& d : dist) total += d.second;
    double sum = 0.0, weight = 0.0;
    for (const auto& [d, w] : dist) {
      if (weight >= kScoreShare * total) break;
      sum += w * d, weight += w;
    }
    return weight > 0.0 ? sum / weight : cap;
  }

  // The support of a plane (what planes are compared by): the inliers counted by how closely they agree,
  // 1 - (d / inlier distance)^2 (a truncated quadratic, as MSAC scores consensus: Torr & Zisserman 2000,
  // "MLESAC", CVIU 78), weighted by centrality, over the samples' total weight. A part that only nearly
  // fits (a wing reflected onto the other wing turned about its shoulder) counts for little.
  double inlier_fraction(const Samples& s, const PlaneState& plane, double inlier_mm) const {
    std::vector<Pair> pairs;
    match(s, plane, pairs, inlier_mm);
    return support_of(s, pairs, inlier_mm);
  }

 private:
  const MeshDistanceField& field_;
  const TriMesh& mesh_;
  const std::vector<dvec3>& vertex_normal_;
  const dvec3 centroid_;
};

// Where planes of normal n start: the offsets about which the samples' projections onto n are most nearly
// symmetric, the highest local peaks of the autoconvolution of their histogram (for a distribution
// symmetric about d it peaks at 2d; a part missing or moved on one side shifts the peak far less than it
// shifts the mean or the median, and the next peaks cover the case where it does). Bins of bin_mm; at
// most `count` offsets, best first, at least 4 bins apart.
std::vector<double> symmetric_offsets(const Samples& s, const dvec3& n, double bin_mm, std::size_t count) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::vector<double> t(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    t[i] = glm::dot(n, s[i].p), lo = std::min(lo, t[i]), hi = std::max(hi, t[i]);
  const auto bins = static_cast<std::size_t>(std::clamp((hi - lo) / bin_mm, 1.0, 1024.0)) + 1;
  const double w = std::max((hi - lo) / static_cast<double>(bins - 1), 1e-12);
  std::vector<double> h(bins, 0.0);
  for (double x : t) h[std::min(bins - 1, static_cast<std::size_t>((x - lo) / w + 0.5))] += 1.0;
  std::vector<double> c(2 * bins - 1, 0.0);
  for (std::size_t sum = 0; sum < c.size(); ++sum) {
    const std::size_t first = sum >= bins ? sum - bins + 1 : 0;
    for (std::size_t i = first; i <= sum / 2; ++i) c[sum] += (i == sum - i ? 1.0 : 2.0) * h[i] * h[sum - i];
  }
  std::vector<std::size_t> peaks;
  for (std::size_t k = 0; k < c.size(); ++k)
    if ((k == 0 || c[k] >= c[k - 1]) && (k + 1 == c.size() || c[k] > c[k + 1])) peaks.push_back(k);
  std::sort(peaks.begin(), peaks.end(), [&](std::size_t a, std::size_t b) { return c[a] > c[b]; });
  std::vector<std::size_t> kept;
  for (std::size_t k : peaks) {
    if (kept.size() >= count) break;
    bool far = true;
    for (std::size_t q : kept) far &= (k > q ? k - q : q - k) >= 8;  // 4 bins of offset (the sum counts 2d)
    if (far) kept.push_back(k);
  }
  std::vector<double> offsets;
  for (std::size_t k : kept) offsets.push_back(lo + 0.5 * static_cast<double>(k) * w);
  return offsets;
}

struct Start {
  std::string name;
  PlaneState plane;
  double score = 0.0;
};

// The candidate normals: principal axes of the whole surface and of its central half, and a Fibonacci
// spiral over the hemisphere (n and -n are the same plane), each with its best symmetric offsets; all
// scored, best first.
std::vector<Start> scored_starts(const MirrorMatcher& matcher, const Samples& score_samples, const Samples& all,
                                 const SurfaceShape& shape, double cap, double bin_mm) {
  std::vector<Start> normals;
  for (int k = 0; k < 3; ++k)
    normals.push_back({fmt::format("principal axis {}", k), {to_dvec3(shape.axes.col(2 - k))}});
  const std::vector<char> central = central_half(all, dvec3(0.0), true);
  dvec3 mean(0.0);
  std::size_t count = 0;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (central[i]) mean += all[i].p, ++count;
  mean /= static_cast<double>(std::max<std::size_t>(count, 1));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < all.size(); ++i)
    if (central[i]) {
      const dvec3 x = all[i].p - mean;
      const Eigen::Vector3d e(x.x, x.y, x.z);
      cov += e * e.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  for (int k = 0; k < 3; ++k)
    normals.push_back({fmt::format("central axis {}", k), {to_dvec3(eig.eigenvectors().col(2 - k))}});
  const double golden = pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < kSphereDirections; ++k) {
    const double z = (k + 0.5) / kSphereDirections, r = std::sqrt(1.0 - z * z);
    normals.push_back({fmt::format("direction {}", k), {dvec3(r * std::cos(golden * k), r * std::sin(golden * k), z)}});
  }
  std::vector<Start> starts;
  for (Start& s : normals) {
    s.plane.n = glm::normalize(s.plane.n);
    for (double d : symmetric_offsets(score_samples, s.plane.n, bin_mm, kOffsetsPerNormal))
      starts.push_back({s.name, {s.plane.n, d}});
  }
  tbb::parallel_for(std::size_t{0}, starts.size(), [&](std::size_t k) {
    starts[k].score = matcher.lower_half_mean(score_samples, starts[k].plane, cap);
  });
  std::sort(starts.begin(), starts.end(), [](const Start& a, const Start& b) { return a.score < b.score; });
  return starts;
}

// The best starts that lie kStartSeparationDeg apart.
std::vector<Start> distinct_best(const std::vector<Start>& sorted, std::size_t count, double separation_deg) {
  std::vector<Start> picked;
  for (const Start& s : sorted) {
    if (picked.size() >= count) break;
    bool far = true;
    for (const Start& p : picked) far &= angle_deg(p.plane.n, s.plane.n) > separation_deg;
    if (far) picked.push_back(s);
  }
  return picked;
}

// Compass search (Kolda, Lewis & Torczon 2003, "Optimization by direct search", SIAM Review 45(3)) on the
// start score over the two tilts of the normal and the offset: brings a coarse start within a fraction of
// a degree of the best plane, where the trimmed ICP converges.
void pattern_search(const MirrorMatcher& matcher, const Samples& s, Start& start, double offset_step, double cap) {
  double step = kSearchStartDeg * pi / 180.0;
  for (int moves = 0; step >= kSearchStopDeg * pi / 180.0 && moves < 200; ++moves) {
    const auto [t1, t2] = tangent_basis(start.plane.n);
    const PlaneState& p = start.plane;
    const PlaneState trials[6] = {{glm::normalize(p.n + std::tan(step) * t1), p.d},
                                  {glm::normalize(p.n - std::tan(step) * t1), p.d},
                                  {glm::normalize(p.n + std::tan(step) * t2), p.d},
                                  {glm::normalize(p.n - std::tan(step) * t2), p.d},
                                  {p.n, p.d + offset_step},
                                  {p.n, p.d - offset_step}};
    double best = start.score;
    int which = -1;
    for (int k = 0; k < 6; ++k) {
      const double score = matcher.lower_half_mean(s, trials[k], cap);
      if (score < best) best = score, which = k;
    }
    if (which >= 0) {
      start.plane = trials[which];
      start.score = best;
    } else {
      step *= 0.5;
      offset_step *= 0.5;
    }
  }
}

// A plane refined by the trimmed ICP from one start.
struct Refined {
  std::string start;
  bool restarted = false;  // moved to a restart that found more inliers
  PlaneState start_plane, plane;
  int iterations = 0;
  double inlier_fraction = 0.0;  // on the samples it was refined on
};

// The Ceres solve of one round's inlier pairs for the plane, in place. False when too few pairs remain.
bool solve_round(const Samples& s, const std::vector<Pair>& pairs, const std::vector<char>& inlier, double loss_scale,
                 PlaneState& plane) {
  ceres::CauchyLoss loss(loss_scale);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  double n[3] = {plane.n.x, plane.n.y, plane.n.z}, d[1] = {plane.d};
  std::size_t used = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!inlier[i] || glm::dot(pairs[i].m, pairs[i].m) == 0.0) continue;  // degenerate triangle: no normal
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MirrorPointToPlane, 1, 3, 1>(
                                 new MirrorPointToPlane{s[i].p, pairs[i].c, pairs[i].m, std::sqrt(s[i].weight)}),
                             &loss, n, d);
    ++used;
  }
  if (used < 10) return false;
  problem.SetManifold(n, new ceres::SphereManifold<3>());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 20;
  so.num_threads = 2;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) throw SolverError("symmetry plane: the Ceres fit failed: " + summary.message);
  plane.n = glm::normalize(dvec3(n[0], n[1], n[2]));
  plane.d = d[0];
  return true;
}

// Trimmed ICP: pairs count while their mirror distance is within a threshold that starts at 3 robust
// standard deviations of the distances (at most max_start_mm: a start known to be close must not let the
// asymmetric parts pull it away) and shrinks to the inlier distance, and their normals agree.
Refined refine_icp(const MirrorMatcher& matcher, const Samples& s, const std::string& name, const PlaneState& start,
                   const FitUnits& u, const SymmetryPlaneOptions& options, int max_rounds, double max_start_mm) {
  Refined f;
  f.start = name;
  f.start_plane = f.plane = start;
  std::vector<Pair> pairs;
  std::vector<char> inlier(s.size());
  double threshold = 0.0;
  for (int it = 0; it < max_rounds; ++it) {
    const double cap = std::max(u.inlier_mm, max_start_mm);
    matcher.match(s, f.plane, pairs, it == 0 ? cap : threshold);
    if (it == 0) {
      std::vector<double> dist(s.size());
      for (std::size_t i = 0; i < s.size(); ++i) dist[i] = pairs[i].distance;
      threshold = std::clamp(3.0 * 1.4826 * median_of(std::move(dist)), u.inlier_mm, cap);
    } else {
      threshold = std::max(u.inlier_mm, kThresholdShrink * threshold);
    }
    for (std::size_t i = 0; i < s.size(); ++i) inlier[i] = pairs[i].agrees && pairs[i].distance <= threshold;
    const PlaneState old = f.plane;
    if (!solve_round(s, pairs, inlier, u.loss_scale, f.plane)) break;
    f.iterations = it + 1;
    const double turned = std::acos(std::min(1.0, glm::dot(f.plane.n, old.n)));
    if (threshold <= u.inlier_mm && turned <= options.convergence_angle_rad &&
        std::abs(f.plane.d - old.d) <= options.convergence_offset_mm)
      break;
  }
  f.inlier_fraction = matcher.inlier_fraction(s, f.plane, u.inlier_mm);
  return f;
}

// The plane refined again from starts turned away from it about two axes in the plane, both ways, by
// stability_start_deg and by kHopDeg: the largest turn of the first four (stability), and the restart with
// the most inliers of all eight.
struct Restarts {
  double stability_deg = 0.0;
  double reference_fraction = 0.0;  // the plane's own inlier fraction on the same samples
  Refined best;
};

Restarts restarts(const MirrorMatcher& matcher, const Samples& s, const PlaneState& plane, const FitUnits& u,
                  const SymmetryPlaneOptions& options) {
  Restarts out;
  out.reference_fraction = matcher.inlier_fraction(s, plane, u.inlier_mm);
  const auto [t1, t2] = tangent_basis(plane.n);
  const int rounds = std::min(options.max_iterations, kCandidateRounds);
  for (const double deg : {options.stability_start_deg, kHopDeg})
    for (const dvec3& t : {t1, -t1, t2, -t2}) {
      const PlaneState start{glm::normalize(plane.n + std::tan(deg * pi / 180.0) * t), plane.d};
      Refined again = refine_icp(matcher, s, "restart", start, u, options, rounds, u.max_start_mm);
      if (deg == options.stability_start_deg)
        out.stability_deg = std::max(out.stability_deg, angle_deg(again.plane.n, plane.n));
      if (again.inlier_fraction > out.best.inlier_fraction) out.best = std::move(again);
    }
  return out;
}

// The figures of the final plane on all samples.
struct FinalFigures {
  double median = 0.0, rms = 0.0, inlier_fraction = 0.0, body_inlier_fraction = 0.0, inlier_rms = 0.0;
  double support = 0.0;        // the centrality-weighted inlier fraction
  dvec3 inlier_centroid{0.0};  // centred
};

FinalFigures final_figures(const MirrorMatcher& matcher, const Samples& s, const PlaneState& plane, double inlier_mm) {
  std::vector<Pair> pairs;
  matcher.match(s, plane, pairs);
  FinalFigures f;
  std::vector<double> abs_r(s.size());
  std::vector<char> inlier(s.size());
  double sum2 = 0.0, in2 = 0.0;
  std::size_t inliers = 0;
  dvec3 centre(0.0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    abs_r[i] = std::abs(pairs[i].residual);
    sum2 += pairs[i].residual * pairs[i].residual;
    inlier[i] = pairs[i].agrees && pairs[i].distance <= inlier_mm;
    if (inlier[i]) in2 += pairs[i].distance * pairs[i].distance, ++inliers, centre += s[i].p;
  }
  f.support = support_of(s, pairs, inlier_mm);
  const auto ns = static_cast<double>(s.size());
  f.median = median_of(std::move(abs_r));
  f.rms = std::sqrt(sum2 / ns);
  f.inlier_fraction = static_cast<double>(inliers) / ns;
  f.inlier_rms = inliers ? std::sqrt(in2 / static_cast<double>(inliers)) : 0.0;
  centre = inliers ? centre / static_cast<double>(inliers) : dvec3(0.0);
  f.inlier_centroid = centre;
  // The body: the central half of the samples about the inliers' centre on the plane.
  const std::vector<char> body = central_half(s, centre - (glm::dot(plane.n, centre) - plane.d) * plane.n, false);
  std::size_t in_body = 0, body_inliers = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (body[i]) ++in_body, body_inliers += inlier[i];
  f.body_inlier_fraction = in_body ? static_cast<double>(body_inliers) / static_cast<double>(in_body) : 0.0;
  return f;
}

// SolverError when a plane at right angles to the best one also mirrors the surface onto itself (a sphere
// or a shape of revolution has many mirror planes; the refinements may all have found the same one).
void check_no_perpendicular_plane(const MirrorMatcher& matcher, const Samples& s, const SurfaceShape& shape,
                                  const PlaneState& best, const dvec3& centre, double best_fraction, double inlier_mm,
                                  const SymmetryPlaneOptions& options) {
  for (int k = 0; k < 3; ++k) {
    const dvec3 e = to_dvec3(shape.axes.col(k));
    dvec3 other = e - glm::dot(e, best.n) * best.n;
    if (glm::length(other) < 0.5) continue;  // (nearly) the best normal itself
    other = glm::normalize(other);
    const double fraction = matcher.inlier_fraction(s, {other, glm::dot(other, centre)}, inlier_mm);
    if (fraction >= options.min_inlier_fraction && fraction >= options.ambiguity_ratio * best_fraction)
      throw SolverError(fmt::format(
          "symmetry plane: ambiguous: a plane at right angles to the best one mirrors {:.1f} % of the surface onto "
          "itself, the best {:.1f} % (ambiguity_ratio {}; a sphere or a shape of revolution has many mirror planes), "
          "so the bilateral plane cannot be told apart",
          100.0 * fraction, 100.0 * best_fraction, options.ambiguity_ratio));
  }
}

// Per input mesh: the distance of each vertex to the mesh mirrored across the plane (empty for a null
// or empty mesh), and its disagreeing regions.
void asymmetry(const std::vector<const TriMesh*>& meshes, SymmetryPlaneResult& r, const SymmetryPlaneOptions& options,
               const ProgressCallback& progress) {
  MeshDistanceOptions mo;
  mo.voxel_size_mm = r.voxel_size_mm;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    if (!meshes[k] || meshes[k]->empty()) {
      r.asymmetry.emplace_back();
      r.asymmetry_regions.emplace_back();
      continue;
    }
    r.asymmetry.push_back(mesh_distance(*meshes[k], reflect_mesh(*meshes[k], r.plane), mo));
    r.asymmetry_regions.push_back(asymmetry_regions(*meshes[k], r.asymmetry.back().vertex_distance_mm, r.plane,
                                                    r.voxel_size_mm, options.regions));
    report_progress(progress, "symmetry plane", 0.8 + 0.2 * (k + 1) / meshes.size());
  }
}

SymmetryTrust judge_trust(const SymmetryPlaneResult& r, const SymmetryPlaneOptions& o) {
  SymmetryTrust t;
  if (r.body_inlier_fraction < o.min_body_inlier_fraction)
    t.reasons.push_back(
        fmt::format("only {:.1f} % of the central half of the surface (body and head) is mirrored onto "
                    "itself within {:.3g} mm ({} voxels); at least {:.1f} % is needed "
                    "(min_body_inlier_fraction)",
                    100.0 * r.body_inlier_fraction, o.inlier_distance_voxels * r.voxel_size_mm,
                    o.inlier_distance_voxels, 100.0 * o.min_body_inlier_fraction));
  const double rms_voxels = r.inlier_rms_mm / r.voxel_size_mm;
  if (rms_voxels > o.max_inlier_rms_voxels)
    t.reasons.push_back(
        fmt::format("the inliers' RMS mirror distance is {:.3g} voxels ({:.3g} mm), above the limit "
                    "{} voxels (max_inlier_rms_voxels)",
                    rms_voxels, r.inlier_rms_mm, o.max_inlier_rms_voxels));
  if (r.stability_deg > o.max_instability_deg)
    t.reasons.push_back(
        fmt::format("restarted {} deg away the plane ends up to {:.3g} deg from where it was, above the "
                    "limit {} deg (max_instability_deg)",
                    o.stability_start_deg, r.stability_deg, o.max_instability_deg));
  t.trustworthy = t.reasons.empty();
  return t;
}

}  // namespace

std::string SymmetryPlaneOptions::validate() const {
  if (max_iterations < 1) return fmt::format("max_iterations {} must be >= 1", max_iterations);
  if (max_points < 100) return fmt::format("max_points {} must be >= 100", max_points);
  if (!(voxel_size_mm >= 0.0) || !std::isfinite(voxel_size_mm))
    return fmt::format("voxel_size_mm {} must be >= 0 (0: automatic)", voxel_size_mm);
  if (!(robust_loss_scale_voxels > 0.0))
    return fmt::format("robust_loss_scale_voxels {} must be > 0", robust_loss_scale_voxels);
  if (!(inlier_distance_voxels > 0.0))
    return fmt::format("inlier_distance_voxels {} must be > 0", inlier_distance_voxels);
  if (!(min_inlier_fraction > 0.0 && min_inlier_fraction <= 1.0))
    return fmt::format("min_inlier_fraction {} must be in (0, 1]", min_inlier_fraction);
  if (!(max_inlier_spread > 0.0 && max_inlier_spread <= 1.0))
    return fmt::format("max_inlier_spread {} must be in (0, 1]", max_inlier_spread);
  if (!(ambiguity_ratio > 0.0 && ambiguity_ratio <= 1.0))
    return fmt::format("ambiguity_ratio {} must be in (0, 1]", ambiguity_ratio);
  if (!(min_body_inlier_fraction >= 0.0 && min_body_inlier_fraction <= 1.0))
    return fmt::format("min_body_inlier_fraction {} must be in [0, 1]", min_body_inlier_fraction);
  if (!(max_inlier_rms_voxels > 0.0)) return fmt::format("max_inlier_rms_voxels {} must be > 0", max_inlier_rms_voxels);
  if (!(max_instability_deg > 0.0)) return fmt::format("max_instability_deg {} must be > 0", max_instability_deg);
  if (!(stability_start_deg > 0.0 && stability_start_deg <= 30.0))
    return fmt::format("stability_start_deg {} must be in (0, 30]", stability_start_deg);
  if (!(convergence_angle_rad >= 0.0) || !(convergence_offset_mm >= 0.0)) return "convergence tolerances must be >= 0";
  return regions.validate();
}

nlohmann::json SymmetryTrust::to_json() const { return {{"trustworthy", trustworthy}, {"reasons", reasons}}; }

nlohmann::json SymmetryPlaneResult::to_json() const {
  nlohmann::json asym = nlohmann::json::array();
  for (std::size_t k = 0; k < asymmetry.size(); ++k) {
    nlohmann::json a = asymmetry[k].to_json();
    if (k < asymmetry_regions.size()) a["regions"] = asymmetry_regions[k].to_json();
    asym.push_back(a);
  }
  nlohmann::json cands = nlohmann::json::array();
  for (const auto& c : candidates)
    cands.push_back({{"start", c.start},
                     {"normal", {c.normal.x, c.normal.y, c.normal.z}},
                     {"inlier_fraction", c.inlier_fraction},
                     {"angle_to_best_deg", c.angle_to_best_deg}});
  return {{"plane",
           {{"normal", {plane.normal.x, plane.normal.y, plane.normal.z}},
            {"point_mm", {plane.point.x, plane.point.y, plane.point.z}},
            {"offset_mm", plane.offset()},
            {"frame", "LPS"},
            {"positive_side", "+x (LPS left)"}}},
          {"voxel_size_mm", voxel_size_mm},
          {"rms_residual_mm", rms_residual_mm},
          {"median_abs_residual_mm", median_abs_residual_mm},
          {"inlier_fraction", inlier_fraction},
          {"support", support},
          {"body_inlier_fraction", body_inlier_fraction},
          {"inlier_rms_mm", inlier_rms_mm},
          {"inlier_rms_voxels", inlier_rms_mm / voxel_size_mm},
          {"stability_deg", stability_deg},
          {"trust", trust.to_json()},
          {"iterations", iterations},
          {"samples", samples},
          {"starts", starts},
          {"start", start},
          {"start_to_final_deg", start_to_final_deg},
          {"candidates", cands},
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

SymmetryPlaneResult fit_symmetry_plane(const std::vector<const TriMesh*>& meshes, const SymmetryPlaneOptions& options,
                                       const ProgressCallback& progress) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("symmetry plane: " + e);
  const TriMesh all = merged_mesh(meshes);
  if (all.empty()) throw InvalidInputError("symmetry plane: the meshes have no triangles");
  report_progress(progress, "symmetry plane", 0.0);
  const MeshDistanceField field(all);  // also checks the indices
  const SurfaceShape shape = surface_shape(all);
  const std::vector<dvec3> normals = vertex_normals(all);
  const Samples samples = with_centrality(centred_samples(all, normals, shape.centroid, options.max_points));
  const Samples refine_samples = strided_subset(samples, kRefineSamples);
  const Samples score_samples = strided_subset(samples, kScoreSamples);
  const Samples stability_samples = strided_subset(samples, kStabilitySamples);
  const MirrorMatcher matcher(field, all, normals, shape.centroid);

  SymmetryPlaneResult r;
  r.voxel_size_mm = options.voxel_size_mm > 0.0 ? options.voxel_size_mm : 0.005 * shape.diagonal;
  FitUnits u;
  u.voxel = r.voxel_size_mm;
  u.inlier_mm = options.inlier_distance_voxels * u.voxel;
  u.loss_scale = options.robust_loss_scale_voxels * u.voxel;
  u.max_start_mm = kMaxStartDistanceFraction * shape.diagonal;
  r.samples = static_cast<int>(samples.size());

  // Starts, scored; the best distinct ones brought close by the pattern search, then refined by the ICP.
  const std::vector<Start> starts = scored_starts(matcher, score_samples, samples, shape, u.max_start_mm, u.voxel);
  r.starts = static_cast<int>(starts.size());
  // The best distinct scored starts, and every principal axis (its best offset) however it scored: the axes
  // of the body are where a bilateral plane usually is, and a moved part can make a wrong plane score best.
  std::vector<Start> picked = distinct_best(starts, kRefinedStarts, kStartSeparationDeg);
  for (const Start& s : starts) {
    if (s.name.rfind("direction", 0) == 0) continue;
    bool seen = false;
    for (const Start& p : picked) seen |= p.name == s.name || angle_deg(p.plane.n, s.plane.n) < kSameCandidateDeg;
    if (!seen) picked.push_back(s);
  }
  report_progress(progress, "symmetry plane", 0.1);
  for (Start& s : picked)
    pattern_search(matcher, score_samples, s, kSearchOffsetFraction * shape.diagonal, u.max_start_mm);
  std::sort(picked.begin(), picked.end(), [](const Start& a, const Start& b) { return a.score < b.score; });
  picked = distinct_best(picked, picked.size(), kSameCandidateDeg);
  report_progress(progress, "symmetry plane", 0.2);
  std::vector<Refined> refined;
  for (std::size_t k = 0; k < picked.size(); ++k) {
    refined.push_back(refine_icp(matcher, refine_samples, picked[k].name, picked[k].plane, u, options,
                                 std::min(options.max_iterations, kCandidateRounds),
                                 kCandidateStartInliers * u.inlier_mm));
    report_progress(progress, "symmetry plane", 0.2 + 0.3 * (k + 1) / picked.size());
  }
  std::stable_sort(refined.begin(), refined.end(),
                   [](const Refined& a, const Refined& b) { return a.inlier_fraction > b.inlier_fraction; });

  // The best on all samples, then restarted from nearby: a restart that finds more inliers replaces it
  // (the trimmed fit can settle in a local minimum where a moved part half fits), and the restarts from
  // stability_start_deg away measure how well the plane is determined.
  Refined best = refine_icp(matcher, samples, refined.front().start, refined.front().plane, u, options,
                            options.max_iterations, u.inlier_mm);
  for (int hop = 0;; ++hop) {
    const Restarts again = restarts(matcher, stability_samples, best.plane, u, options);
    if (hop >= kMaxHops || !(again.best.inlier_fraction > again.reference_fraction + kHopGain)) {
      r.stability_deg = again.stability_deg;
      break;
    }
    best = refine_icp(matcher, samples, best.start, again.best.plane, u, options, options.max_iterations, u.inlier_mm);
    best.restarted = true;
  }
  const FinalFigures fig = final_figures(matcher, samples, best.plane, u.inlier_mm);
  report_progress(progress, "symmetry plane", 0.7);
  if (fig.support < options.min_inlier_fraction)
    throw SolverError(fmt::format(
        "symmetry plane: no detectable bilateral symmetry: the best mirror plane maps only {:.1f} % of the surface "
        "({:.1f} % weighted toward the centre) onto itself within {:.3g} mm ({} voxels of {:.3g} mm, normals within "
        "45 deg), below min_inlier_fraction {:.1f} % (median residual {:.3g} mm, {} starts tried, the best from {})",
        100.0 * fig.inlier_fraction, 100.0 * fig.support, u.inlier_mm, options.inlier_distance_voxels, u.voxel,
        100.0 * options.min_inlier_fraction, fig.median, starts.size(), best.start));
  if (fig.inlier_rms > options.max_inlier_spread * u.inlier_mm)
    throw SolverError(fmt::format(
        "symmetry plane: no detectable bilateral symmetry: the {:.1f} % of the surface that the best mirror plane "
        "maps within {:.3g} mm of itself agrees only loosely, RMS {:.3g} mm = {:.2f} of that distance, above "
        "max_inlier_spread {} (a symmetric specimen agrees to its noise; chance agreement of a shape without "
        "symmetry spreads evenly, 0.58)",
        100.0 * fig.inlier_fraction, u.inlier_mm, fig.inlier_rms, fig.inlier_rms / u.inlier_mm,
        options.max_inlier_spread));
  const double best_fraction = matcher.inlier_fraction(refine_samples, best.plane, u.inlier_mm);
  for (const Refined& c : refined)
    if (angle_deg(c.plane.n, best.plane.n) > kDistinctPlaneDeg && c.inlier_fraction >= options.min_inlier_fraction &&
        c.inlier_fraction >= options.ambiguity_ratio * best_fraction)
      throw SolverError(fmt::format(
          "symmetry plane: ambiguous: two distinct mirror planes ({:.1f} deg apart) map {:.1f} % and {:.1f} % of the "
          "surface onto itself (ambiguity_ratio {}; a sphere or a box has several), so the bilateral plane cannot be "
          "told apart",
          angle_deg(c.plane.n, best.plane.n), 100.0 * best_fraction, 100.0 * c.inlier_fraction,
          options.ambiguity_ratio));
  check_no_perpendicular_plane(matcher, refine_samples, shape, best.plane, fig.inlier_centroid, best_fraction,
                               u.inlier_mm, options);
  report_progress(progress, "symmetry plane", 0.8);

  dvec3 normal = best.plane.n;
  const double sign = normal.x < 0.0 ? -1.0 : 1.0;  // toward +x, the LPS left
  normal *= sign;
  const dvec3 on_plane =
      fig.inlier_centroid - (glm::dot(best.plane.n, fig.inlier_centroid) - best.plane.d) * best.plane.n;
  r.plane = {normal, shape.centroid + on_plane};
  r.iterations = best.iterations;
  r.median_abs_residual_mm = fig.median;
  r.rms_residual_mm = fig.rms;
  r.inlier_fraction = fig.inlier_fraction;
  r.support = fig.support;
  r.body_inlier_fraction = fig.body_inlier_fraction;
  r.inlier_rms_mm = fig.inlier_rms;
  r.start = best.restarted ? best.start + " (moved by a restart)" : best.start;
  for (const Start& s : starts)
    if (s.name == best.start) r.start_to_final_deg = angle_deg(s.plane.n, best.plane.n);
  for (const Refined& c : refined)
    r.candidates.push_back(
        {c.start, c.plane.n * (c.plane.n.x < 0.0 ? -1.0 : 1.0), c.inlier_fraction, angle_deg(c.plane.n, best.plane.n)});
  r.trust = judge_trust(r, options);

  if (options.compute_asymmetry) asymmetry(meshes, r, options, progress);
  report_progress(progress, "symmetry plane", 1.0);
  return r;
}

}  // namespace ivorybill::surface
