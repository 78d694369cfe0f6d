#include "rig/pose_tracking.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"
#include "rig/articular_patches.h"
#include "rig/fit_support.h"
#include "surface/mesh_distance.h"
#include "surface/voxel_surface.h"

namespace ivorybill::rig {
namespace {

constexpr double kPi = 3.14159265358979323846;

// n directions spread evenly over the sphere (Fibonacci lattice).
std::vector<glm::dvec3> sphere_directions(int n) {
  std::vector<glm::dvec3> out;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, r = std::sqrt(std::max(0.0, 1.0 - z * z));
    out.push_back({r * std::cos(golden * i), r * std::sin(golden * i), z});
  }
  return out;
}

}  // namespace

std::string TrackingLink::name() const { return fmt::format("{}", fmt::join(bones, "+")); }

std::vector<TrackingLink> default_wing_chain() {
  std::vector<TrackingLink> c = {{{"sternum"}, "", ""}};
  for (const std::string s : {"l_", "r_"}) {
    c.push_back({{s + "humerus"}, "sternum", s + "shoulder"});
    c.push_back({{s + "radius", s + "ulna"}, s + "humerus", s + "elbow", true, {s + "radioulna"}});
    c.push_back({{s + "carpometacarpus"}, s + "radius+" + s + "ulna", s + "wrist", true});
  }
  return c;
}

RigidRegistrationOptions bone_registration_options(double voxel_mm, double max_rms_mm) {
  RigidRegistrationOptions ro;
  ro.max_rms_mm = max_rms_mm;
  ro.convergence_rotation_deg = 0.01;
  ro.convergence_translation_mm = 0.01 * voxel_mm;
  ro.convergence_displacement_mm = 0.05 * voxel_mm;
  ro.max_iterations = 100;
  ro.starts_kept = 5;
  ro.start_rounds = 10;
  ro.max_points = 1500;
  ro.min_overlap_fraction = 0.75;
  // Every kept start settled and polished on the distance field, the lowest cost kept: where the rounds alone
  // stopped in a flat valley hung on the last bits of the start (a shoulder centre moved by 1e-12 mm turned the
  // sample's right humerus by up to 5 degrees and lost its hand), and the start that the coarse rounds ranked first
  // is not always the one that settles lowest.
  ro.converge_every_start = true;
  ro.polish_on_field = true;
  return ro;
}

std::string PoseTrackingOptions::validate() const {
  if (directions < 1 || directions > 10000) return fmt::format("directions {} must be in [1, 10000]", directions);
  if (spins < 1 || spins > 360) return fmt::format("spins {} must be in [1, 360]", spins);
  if (score_points < 10) return fmt::format("score_points {} must be at least 10", score_points);
  if (starts_refined < 1) return fmt::format("starts_refined {} must be at least 1", starts_refined);
  if (!(max_dislocation_mm > 0.0)) return fmt::format("max_dislocation_mm {} must be > 0", max_dislocation_mm);
  if (!(max_on_found_fraction >= 0.0 && max_on_found_fraction <= 1.0))
    return fmt::format("max_on_found_fraction {} must be in [0, 1]", max_on_found_fraction);
  if (!(min_spin_contrast_voxels >= 0.0) || !std::isfinite(min_spin_contrast_voxels))
    return fmt::format("min_spin_contrast_voxels {} must be a finite number >= 0", min_spin_contrast_voxels);
  return registration.validate();
}

nlohmann::json TrackedBone::to_json() const {
  nlohmann::json j = {{"bone", bone},
                      {"moved", moved},
                      {"ok", ok},
                      {"starts_scored", starts},
                      {"on_found_fraction", on_found_fraction},
                      {"seconds", seconds}};
  if (ok) {
    j["registration"] = registration.to_json();
    j["spin"] = {
        {"contrast_mm", spin_contrast_mm}, {"determined", spin_determined}, {"least_twist_turn_deg", spin_turn_deg}};
  } else {
    j["reason"] = reason;
  }
  return j;
}

std::vector<std::string> default_rigid_with_torso() {
  return {"thoracic_spine", "synsacrum", "furcula", "l_coracoid", "r_coracoid", "l_scapula", "r_scapula"};
}

namespace {

// The second scan's voxels a moved first-scan bone covers: each bone voxel of the second scan within the moved
// bone's box is carried back by the inverse motion; landing on one of the bone's voxels it is explained (taken out
// of the next bones' targets) and labelled the bone's in `labels` where still 0 (bones found earlier keep their
// voxels); landing next to one (26 neighbours), on the partial-volume rim the two grids cut differently, it is
// labelled but left in the targets: a grown bone would eat the articular ends of its neighbours (on true bone
// labels the forearm, robbed of its proximal end, slid along its axis and the elbow's line moved 3 mm).
void explain(const BoneSeparationResult& first, const SeparatedBone& bone, const RigidTransform& motion,
             const LabelMap& second_mask, std::vector<std::uint8_t>& explained, LabelMap& labels, std::uint8_t label) {
  const ImageGeometry& g1 = first.labels.geometry;
  const ImageGeometry& g2 = second_mask.geometry;
  std::array<std::int64_t, 3> lo{g2.dims[0], g2.dims[1], g2.dims[2]}, hi{-1, -1, -1};
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 c(corner & 1 ? bone.bbox_max[0] + 1 : bone.bbox_min[0] - 1,
                       corner & 2 ? bone.bbox_max[1] + 1 : bone.bbox_min[1] - 1,
                       corner & 4 ? bone.bbox_max[2] + 1 : bone.bbox_min[2] - 1);
    const glm::dvec3 q = g2.physical_to_index(motion.apply(g1.index_to_physical(c)));
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], static_cast<std::int64_t>(std::floor(q[a]))),
      hi[a] = std::max(hi[a], static_cast<std::int64_t>(std::ceil(q[a])));
  }
  for (int a = 0; a < 3; ++a) lo[a] = std::max<std::int64_t>(0, lo[a]), hi[a] = std::min(g2.dims[a] - 1, hi[a]);
  const RigidTransform back = motion.inverse();
  auto is_bone = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return i >= 0 && j >= 0 && k >= 0 && i < g1.dims[0] && j < g1.dims[1] && k < g1.dims[2] &&
           first.labels.at(i, j, k) == bone.label;
  };
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
        const std::size_t v = g2.linear_index(i, j, k);
        if (!second_mask.voxels[v]) continue;
        const glm::dvec3 q = g1.physical_to_index(back.apply(g2.index_to_physical(glm::dvec3(i, j, k))));
        const std::int64_t a = std::llround(q.x), b = std::llround(q.y), c = std::llround(q.z);
        if (is_bone(a, b, c)) {
          explained[v] = 1;
          if (labels.voxels[v] == 0) labels.voxels[v] = label;
          continue;
        }
        if (labels.voxels[v] != 0) continue;
        for (int n = 0; n < 27; ++n)
          if (is_bone(a + n % 3 - 1, b + (n / 3) % 3 - 1, c + n / 9 - 1)) {
            labels.voxels[v] = label;
            break;
          }
      }
}

// The fraction of `points` (first scan) that `motion` carries beside voxels of `labels` (second scan) already
// labelled: within the 26-neighbourhood of the voxel each lands in.
double fraction_beside_labelled(const std::vector<glm::dvec3>& points, const RigidTransform& motion,
                                const LabelMap& labels) {
  if (points.empty()) return 0.0;
  const ImageGeometry& g = labels.geometry;
  std::size_t beside = 0;
  for (const auto& p : points) {
    const glm::dvec3 q = g.physical_to_index(motion.apply(p));
    const std::int64_t a = std::llround(q.x), b = std::llround(q.y), c = std::llround(q.z);
    for (int n = 0; n < 27; ++n) {
      const std::int64_t i = a + n % 3 - 1, j = b + (n / 3) % 3 - 1, k = c + n / 9 - 1;
      if (i >= 0 && j >= 0 && k >= 0 && i < g.dims[0] && j < g.dims[1] && k < g.dims[2] && labels.at(i, j, k) != 0) {
        ++beside;
        break;
      }
    }
  }
  return static_cast<double>(beside) / static_cast<double>(points.size());
}

// The surface of the second scan's bone not yet explained, within `radius` mm of `centre` (voxel_set_surface:
// vertices on voxel-face midpoints, as the first scan's points). Empty when nothing is left there.
TriMesh unexplained_surface(const LabelMap& second_mask, const std::vector<std::uint8_t>& explained,
                            const glm::dvec3& centre, double radius) {
  const ImageGeometry& g = second_mask.geometry;
  std::array<std::int64_t, 3> lo{}, hi{};
  for (int a = 0; a < 3; ++a) lo[a] = g.dims[a], hi[a] = -1;
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec3 p = centre + radius * glm::dvec3(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    const glm::dvec3 q = g.physical_to_index(p);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], static_cast<std::int64_t>(std::floor(q[a])) - 1);
      hi[a] = std::max(hi[a], static_cast<std::int64_t>(std::ceil(q[a])) + 1);
    }
  }
  return surface::voxel_set_surface(g, lo, hi, [&](std::int64_t i, std::int64_t j, std::int64_t k, std::size_t w) {
    return second_mask.voxels[w] && !explained[w] &&
           glm::length(g.index_to_physical(glm::dvec3(i, j, k)) - centre) <= radius;
  });
}

// The starts of a bone hanging from a parent moved by P at `pivot` (first scan): P itself (the joint unmoved), and
// the rotations about P(pivot) that turn the bone's direction from the pivot (towards its centroid) onto each of
// `directions` directions, each with `spins` turns about that direction.
std::vector<RigidTransform> joint_starts(const RigidTransform& P, const glm::dvec3& pivot, const glm::dvec3& centroid,
                                         const PoseTrackingOptions& options) {
  std::vector<RigidTransform> out = {P};
  const glm::dvec3 moved_pivot = P.apply(pivot);
  glm::dvec3 a = centroid - pivot;
  a = glm::length(a) > 1e-9 ? glm::normalize(a) : glm::dvec3(1, 0, 0);
  for (const glm::dvec3& u : sphere_directions(options.directions))
    for (int k = 0; k < options.spins; ++k) {
      const glm::dmat3 r = axis_angle_rotation(u, 2.0 * kPi * k / options.spins) * rotation_between(a, u);
      out.push_back({r, moved_pivot - r * pivot});
    }
  return out;
}

// The root-mean-square truncated distance of every stride-th moved point to the surface.
double rms_distance(const RigidTransform& motion, const std::vector<glm::dvec3>& points, std::size_t stride,
                    const surface::MeshDistanceField& field, double cap_mm) {
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < points.size(); i += stride, ++n)
    s += std::min(cap_mm * cap_mm, std::pow(field.unsigned_distance(motion.apply(points[i])), 2));
  return std::sqrt(s / static_cast<double>(std::max<std::size_t>(1, n)));
}

// The starts_refined starts whose moved points (score_points of them, strided) lie closest to the surface:
// truncated mean squared distance, truncated at the registration's max_correspondence_mm.
std::vector<RigidTransform> closest_starts(const std::vector<RigidTransform>& starts,
                                           const std::vector<glm::dvec3>& points,
                                           const surface::MeshDistanceField& field,
                                           const PoseTrackingOptions& options) {
  const std::size_t stride = std::max<std::size_t>(1, points.size() / static_cast<std::size_t>(options.score_points));
  std::vector<std::pair<double, std::size_t>> score;
  for (std::size_t c = 0; c < starts.size(); ++c)
    score.emplace_back(rms_distance(starts[c], points, stride, field, options.registration.max_correspondence_mm), c);
  std::sort(score.begin(), score.end());
  std::vector<RigidTransform> kept;
  for (std::size_t k = 0; k < score.size() && k < static_cast<std::size_t>(options.starts_refined); ++k)
    kept.push_back(starts[score[k].second]);
  return kept;
}

// Measures how well the surface fixes the bone's spin about its long axis and, for a least-twist link whose spin
// it does not fix, turns the found motion about that axis (in the second scan) to the spin that twists it least
// relative to its parent's motion P: the turn phi maximising trace(P^T Rot(a, phi) R), in closed form.
void settle_spin(const TrackingLink& link, const std::vector<glm::dvec3>& source,
                 const surface::MeshDistanceField& field, const RigidTransform& P, double voxel_mm,
                 const PoseTrackingOptions& options, TrackedBone& t) {
  const detail::PrincipalAxes pa = detail::principal_axes(source);
  const glm::dvec3 c(pa.mean.x(), pa.mean.y(), pa.mean.z()), axis(pa.axes(0, 2), pa.axes(1, 2), pa.axes(2, 2));
  RigidTransform& T = t.registration.transform;
  const glm::dvec3 c2 = T.apply(c), a2 = glm::normalize(T.rotation * axis);
  auto turned = [&](double phi) {
    const glm::dmat3 r = axis_angle_rotation(a2, phi) * T.rotation;
    return RigidTransform{r, c2 - r * c};
  };
  const std::size_t stride = std::max<std::size_t>(
      1, source.size() / static_cast<std::size_t>(std::max(1, options.registration.coarse_points)));
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (int k = 0; k < 72; ++k) {
    const double rms =
        rms_distance(turned(k * 5.0 * kPi / 180.0), source, stride, field, options.registration.max_correspondence_mm);
    lo = std::min(lo, rms), hi = std::max(hi, rms);
  }
  t.spin_contrast_mm = hi - lo;
  t.spin_determined = t.spin_contrast_mm >= options.min_spin_contrast_voxels * voxel_mm;
  if (t.spin_determined || !link.least_twist) return;
  // trace(P^T Rot R) = trace(Rot M), M = R P^T; Rot = I + sin(phi) K + (1 - cos(phi)) K^2 with K = [a2]_x.
  const glm::dmat3 K(0.0, a2.z, -a2.y, -a2.z, 0.0, a2.x, a2.y, -a2.x, 0.0);
  const glm::dmat3 M = T.rotation * glm::transpose(P.rotation);
  auto trace = [](const glm::dmat3& m) { return m[0][0] + m[1][1] + m[2][2]; };
  const double phi = std::atan2(trace(K * M), -trace(K * K * M));
  T = turned(phi);
  t.registration.rotation_deg = rotation_angle_deg(T.rotation);
  t.spin_turn_deg = phi * 180.0 / kPi;
}

}  // namespace

PoseTrackingResult track_bones(const BoneSeparationResult& first, const LabelMap& second_mask,
                               const std::vector<TrackingLink>& chain, const std::map<std::string, glm::dvec3>& pivots,
                               const std::vector<std::string>& rigid_with_torso, const PoseTrackingOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("pose tracking: " + e);
  if (second_mask.voxels.size() != static_cast<std::size_t>(second_mask.geometry.voxel_count()))
    throw InvalidInputError("pose tracking: the second scan's bone mask does not match its geometry");
  PoseTrackingResult result;
  result.labels.geometry = second_mask.geometry;
  result.labels.voxels.assign(second_mask.voxels.size(), 0);
  std::vector<std::uint8_t> explained(second_mask.voxels.size(), 0);
  auto& out = result.bones;
  std::map<std::string, std::vector<glm::dvec3>> points_of;  // first-scan surface points per link
  for (const TrackingLink& link : chain) {
    const auto t0 = std::chrono::steady_clock::now();
    TrackedBone t;
    t.bone = link.name();
    auto done = [&](TrackedBone&& tb) {
      tb.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out[link.name()] = std::move(tb);
    };
    if (!link.parent.empty() && !out.count(link.parent)) {
      const bool listed =
          std::any_of(chain.begin(), chain.end(), [&](const TrackingLink& l) { return l.name() == link.parent; });
      throw InvalidInputError(fmt::format("pose tracking: {} hangs from {}, which {}", t.bone, link.parent,
                                          listed ? "comes later in the chain" : "is not in the chain"));
    }
    std::vector<const SeparatedBone*> parts;
    std::vector<glm::dvec3> source;
    const auto first_absent = [&](const std::vector<std::string>& bones) {
      const auto it = std::find_if(bones.begin(), bones.end(), [&](const std::string& b) { return !first.find(b); });
      return it == bones.end() ? std::string() : *it;
    };
    const std::string absent = first_absent(link.bones);
    const bool instead = !absent.empty() && !link.or_else.empty() && first_absent(link.or_else).empty();
    if (!absent.empty() && !instead) {
      t.reason = absent + " not found in the first scan";
      done(std::move(t));
      continue;
    }
    double volume = 0.0;
    t.moved = instead ? link.or_else : link.bones;
    for (const auto& b : t.moved) {
      const SeparatedBone* sb = first.find(b);
      parts.push_back(sb);
      const auto p = bone_surface_points(first.labels, *sb);
      source.insert(source.end(), p.begin(), p.end());
      t.centroid += sb->volume_mm3 * sb->centroid, volume += sb->volume_mm3;
    }
    // The torso moves as one body with its rigid companions (those found): a sternum alone is a plate that slides
    // in its own plane onto the coracoids it touches (2.5 mm on the tiny phantom).
    if (link.parent.empty())
      for (const auto& name : rigid_with_torso)
        if (const SeparatedBone* sb = first.find(name)) {
          parts.push_back(sb);
          const auto p = bone_surface_points(first.labels, *sb);
          source.insert(source.end(), p.begin(), p.end());
          t.centroid += sb->volume_mm3 * sb->centroid, volume += sb->volume_mm3;
        }
    t.centroid /= volume;
    points_of[t.bone] = source;

    std::vector<RigidTransform> candidates;
    glm::dvec3 pivot = t.centroid;  // the joint it hangs at, first scan
    glm::dvec3 reach_centre = t.centroid;
    double reach = 0.0;
    if (link.parent.empty()) {
      candidates.push_back(RigidTransform{});
      for (const auto& p : source) reach = std::max(reach, glm::length(p - t.centroid));
    } else {
      const TrackedBone& parent = out.at(link.parent);
      if (!parent.ok) {
        t.reason = fmt::format("its parent {} was not found in the second scan", link.parent);
        done(std::move(t));
        continue;
      }
      // The pivot: the joint's centre, else the bone's surface point nearest to the parent's surface.
      if (const auto it = pivots.find(link.joint); it != pivots.end()) {
        pivot = it->second;
      } else {
        double best = std::numeric_limits<double>::infinity();
        const auto& pp = points_of.at(link.parent);
        for (std::size_t i = 0; i < source.size(); i += 4)
          for (std::size_t k = 0; k < pp.size(); k += 4)
            if (const double d = glm::dot(source[i] - pp[k], source[i] - pp[k]); d < best) best = d, pivot = source[i];
      }
      const RigidTransform& P = parent.registration.transform;
      reach_centre = P.apply(pivot);
      for (const auto& p : source) reach = std::max(reach, glm::length(p - pivot));
      candidates = joint_starts(P, pivot, t.centroid, options);
    }
    const TriMesh target = unexplained_surface(second_mask, explained, reach_centre, reach + 10.0);
    if (target.empty()) {
      t.reason = fmt::format("no bone of the second scan is left within {:.0f} mm of where it should be", reach + 10.0);
      done(std::move(t));
      continue;
    }
    const surface::MeshDistanceField field(target);
    t.starts = static_cast<int>(candidates.size());
    const std::vector<RigidTransform> kept = closest_starts(candidates, source, field, options);
    RigidRegistrationOptions ro = options.registration;
    ro.bone = t.bone;
    ro.try_principal_axes_starts = false;
    try {
      t.registration = register_rigid(source, field, ro, kept);
      t.ok = true;
    } catch (const Error& e) {
      t.reason = fmt::format("registration between the scans failed: {}", e.what());
    }
    if (t.ok && !link.parent.empty()) {
      const glm::dvec3 sp = second_mask.geometry.spacing;
      settle_spin(link, source, field, out.at(link.parent).registration.transform, std::cbrt(sp.x * sp.y * sp.z),
                  options, t);
    }
    // A joint does not come apart: the pivot carried by the bone's motion stays where its parent carries it.
    if (t.ok && !link.parent.empty()) {
      const double gap = glm::length(t.registration.transform.apply(pivot) - reach_centre);
      if (gap > options.max_dislocation_mm) {
        t.ok = false;
        t.reason = fmt::format(
            "the registration that fits best ({:.2f} mm RMS) takes it {:.1f} mm away from {} (at most "
            "{:.1f} mm): a wrong match, not the bone",
            t.registration.rms_mm, gap, link.joint.empty() ? link.parent : link.joint, options.max_dislocation_mm);
      }
    }
    // Nor does it lie along bones found before it: that is their rim (see max_on_found_fraction).
    if (t.ok && !link.parent.empty()) {
      t.on_found_fraction = fraction_beside_labelled(source, t.registration.transform, result.labels);
      if (t.on_found_fraction > options.max_on_found_fraction) {
        t.ok = false;
        t.reason = fmt::format(
            "the registration that fits best ({:.2f} mm RMS) lays {:.0f} % of its surface beside bones found before "
            "it (at most {:.0f} %): it fits their rim, a wrong match, not the bone",
            t.registration.rms_mm, 100.0 * t.on_found_fraction, 100.0 * options.max_on_found_fraction);
      }
    }
    if (t.ok)
      for (const SeparatedBone* sb : parts)
        explain(first, *sb, t.registration.transform, second_mask, explained, result.labels, sb->label);
    done(std::move(t));
  }
  return result;
}

}  // namespace ivorybill::rig
