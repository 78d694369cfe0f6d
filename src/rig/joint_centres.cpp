#include "rig/joint_centres.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.h"

namespace ivorybill::rig {

std::string to_string(JointKind kind) { return kind == JointKind::ball ? "ball" : "hinge"; }

std::vector<JointSpec> default_joint_table() {
  std::vector<JointSpec> t;
  for (const std::string s : {"l_", "r_"}) {
    t.push_back({s + "shoulder",
                 JointKind::ball,
                 {s + "humerus"},
                 {s + "coracoid", s + "scapula"},
                 {},
                 {s + "coracoid", s + "scapula"}});
    // The forearm: radius and ulna, or the one piece holding both (radioulna, rig/bone_naming.h).
    const std::vector<std::string> forearm = {s + "radius", s + "ulna", s + "radioulna"};
    t.push_back({s + "elbow", JointKind::hinge, {s + "humerus"}, forearm, {s + "coracoid", s + "scapula"}});
    t.push_back({s + "wrist", JointKind::hinge, {s + "carpometacarpus"}, forearm, {}});
  }
  return t;
}

std::string JointCentreOptions::validate() const {
  for (const auto& j : joints) {
    if (j.joint.empty()) return "a joint of the table has no name";
    if (j.bones.empty() || j.adjacent.empty()) return "joint " + j.joint + ": bones and adjacent must not be empty";
  }
  if (auto e = ball_patch.validate(); !e.empty()) return "ball_patch: " + e;
  if (auto e = hinge_patch.validate(); !e.empty()) return "hinge_patch: " + e;
  if (auto e = ellipsoid.validate(); !e.empty()) return "ellipsoid: " + e;
  if (auto e = sphere.validate(); !e.empty()) return "sphere: " + e;
  if (auto e = hinge.validate(); !e.empty()) return "hinge: " + e;
  if (!(end_cap_min_half_angle_deg >= 0.0 && end_cap_min_half_angle_deg <= 180.0))
    return fmt::format("end_cap_min_half_angle_deg {} must be in [0, 180]", end_cap_min_half_angle_deg);
  if (!(end_cap_min_coverage >= 0.0 && end_cap_min_coverage <= 10.0))
    return fmt::format("end_cap_min_coverage {} must be in [0, 10]", end_cap_min_coverage);
  if (!(hinge_end_cap_fraction >= 0.0 && hinge_end_cap_fraction <= 1.0))
    return fmt::format("hinge_end_cap_fraction {} must be in [0, 1]", hinge_end_cap_fraction);
  if (!(ball_end_cap_fraction >= 0.0 && ball_end_cap_fraction <= 1.0))
    return fmt::format("ball_end_cap_fraction {} must be in [0, 1]", ball_end_cap_fraction);
  if (!(ball_cap_min_half_angle_deg >= 0.0 && ball_cap_min_half_angle_deg <= 180.0))
    return fmt::format("ball_cap_min_half_angle_deg {} must be in [0, 180]", ball_cap_min_half_angle_deg);
  if (!(correlation_length_voxels >= 0.0) || !std::isfinite(correlation_length_voxels))
    return fmt::format("correlation_length_voxels {} must be a finite number >= 0", correlation_length_voxels);
  return "";
}

nlohmann::json JointCentreDetail::to_json() const {
  return {{"joint", spec.joint},
          {"kind", to_string(spec.kind)},
          {"bones", patch.bones_used},
          {"adjacent", patch.adjacent_used},
          {"patch_points", patch.points.size()},
          {"fit", fit},
          {"fit_report", fit_report},
          {"estimate", estimate.to_json()}};
}

namespace {

CentreEstimate unidentifiable(const JointSpec& spec, const std::string& method, const std::string& reason) {
  CentreEstimate e;
  e.joint = spec.joint;
  e.method = method;
  e.identifiable = false;
  e.reason = reason;
  e.covariance = glm::dmat3(unidentified_variance_mm2);
  return e;
}

// Ball: ellipsoid, sphere when the ellipsoid is not identifiable and the fallback is on.
CentreEstimate fit_ball(const JointSpec& spec, const std::vector<glm::dvec3>& pts, const JointCentreOptions& o,
                        std::string& fit, nlohmann::json& report) {
  EllipsoidFitOptions eo = o.ellipsoid;
  eo.joint = spec.joint;
  EllipsoidFitResult er = fit_ellipsoid(pts, eo);
  fit = "ellipsoid";
  er.estimate.joint = spec.joint;
  report = er.to_json();
  if (er.estimate.identifiable || !o.sphere_fallback) return er.estimate;
  SphereFitOptions so = o.sphere;
  so.joint = spec.joint;
  SphereFitResult sr = fit_sphere(pts, so);
  sr.estimate.joint = spec.joint;
  if (!sr.estimate.identifiable) {
    sr.estimate.reason = "ellipsoid: " + er.estimate.reason + "; sphere: " + sr.estimate.reason;
    return sr.estimate;
  }
  fit = "sphere";
  report = sr.to_json();
  sr.estimate.reason = "";
  return sr.estimate;
}

// Hinge: cylinder axis; the centre is the axis point nearest the patch centroid, uniform along the axis
// over the patch's axial extent.
CentreEstimate fit_hinge_centre(const BoneSeparationResult& sep, const JointCentreDetail& detail,
                                const JointCentreOptions& o, std::string& fit, nlohmann::json& report) {
  const JointSpec& spec = detail.spec;
  const std::vector<glm::dvec3>& pts = detail.patch.points;
  HingeFitOptions ho = o.hinge;
  ho.joint = spec.joint;
  if (glm::length(ho.axis_hint) == 0.0) {
    // Flexion-plane normal from the first fitted and first adjacent bone found; sin(angle) > 0.2 (12 deg).
    const glm::dvec3 n = glm::cross(sep.find(detail.patch.bones_used.front())->main_axis,
                                    sep.find(detail.patch.adjacent_used.front())->main_axis);
    if (glm::length(n) > 0.2) ho.axis_hint = glm::normalize(n);
  }
  ho.model = HingeModel::cylinder;
  const HingeFitResult hr = fit_hinge(pts, ho);
  fit = "cylinder";
  report = hr.to_json();
  CentreEstimate e;
  e.joint = spec.joint;
  e.method = "hinge_cylinder";
  glm::dvec3 mean(0.0);
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  const glm::dvec3 d = glm::normalize(hr.axis);
  e.centre = hr.point + glm::dot(mean - hr.point, d) * d;
  const double along = hr.axial_extent_mm * hr.axial_extent_mm / 12.0;
  e.covariance = hr.point_covariance + along * glm::outerProduct(d, d);
  e.identifiable = hr.identifiable;
  e.reason = hr.reason;
  // A failed fit's covariance may be zero (too few points to compute one): never pass that off as certainty.
  if (!hr.identifiable) e.covariance = glm::dmat3(unidentified_variance_mm2);
  return e;
}

// The end cap of the fitted bones (one bone, or several ending together: the radius and ulna at the wrist) as one
// body (see JointCentreOptions::hinge_end_cap_fraction); sets patch.reason when it cannot be taken.
void end_cap_patch(const BoneSeparationResult& sep, const JointSpec& spec, double fraction, ArticularPatch& patch) {
  patch = ArticularPatch{};
  std::vector<const SeparatedBone*> own_bones;
  for (const auto& n : spec.bones)
    if (const SeparatedBone* b = sep.find(n)) own_bones.push_back(b), patch.bones_used.push_back(n);
  if (own_bones.empty()) {
    patch.reason = fmt::format("{} not found in the bone mask", fmt::join(spec.bones, "/"));
    return;
  }
  std::vector<glm::dvec3> adjacent_points;
  for (const auto& n : spec.adjacent)
    if (const SeparatedBone* a = sep.find(n)) {
      patch.adjacent_used.push_back(n);
      const auto p = bone_surface_points(sep.labels, a->label);
      adjacent_points.insert(adjacent_points.end(), p.begin(), p.end());
    }
  const std::string names = fmt::format("{}", fmt::join(patch.bones_used, "+"));
  if (patch.adjacent_used.empty()) {
    patch.reason = fmt::format("{} (adjacent to {}) not found in the bone mask", fmt::join(spec.adjacent, "/"), names);
    return;
  }
  // The body: volume-weighted centroid, the largest bone's axis, the longest bone's length.
  glm::dvec3 centroid(0.0);
  double volume = 0.0, length = 0.0;
  const SeparatedBone* largest = own_bones.front();
  std::vector<glm::dvec3> own;
  std::vector<bool> own_cut;
  for (const SeparatedBone* b : own_bones) {
    centroid += b->volume_mm3 * b->centroid, volume += b->volume_mm3;
    length = std::max(length, b->length_mm);
    if (b->volume_mm3 > largest->volume_mm3) largest = b;
    std::vector<bool> cut;
    const auto p = bone_surface_points(sep.labels, b->label, &cut);
    own.insert(own.end(), p.begin(), p.end());
    own_cut.insert(own_cut.end(), cut.begin(), cut.end());
  }
  centroid /= volume;
  const glm::dvec3 axis = glm::normalize(largest->main_axis);
  const double cap_mm = fraction * length;
  double hi = -1e300, lo = 1e300;
  for (const auto& p : own)
    hi = std::max(hi, glm::dot(p - centroid, axis)), lo = std::min(lo, glm::dot(p - centroid, axis));
  // Which end (+1: along the axis). With far_from: the end away from those bones' centroid. Otherwise the end
  // whose cap comes closest to the adjacent bones' surface: the joint's contact (a bone's centroid can mislead:
  // a folded hand points its far end back toward the forearm's middle).
  double sign = 1.0;
  if (!spec.far_from.empty() || !spec.near_to.empty()) {
    const bool far = !spec.far_from.empty();
    const std::vector<std::string>& refs = far ? spec.far_from : spec.near_to;
    glm::dvec3 ref(0.0);
    double w = 0.0;
    for (const auto& n : refs)
      if (const SeparatedBone* r = sep.find(n))
        ref += std::max(1.0, r->volume_mm3) * r->centroid, w += std::max(1.0, r->volume_mm3);
    if (!(w > 0.0)) {
      patch.reason = fmt::format("no bone of {} found to tell the joint's end of {}", fmt::join(refs, "/"), names);
      return;
    }
    const bool toward_plus = glm::dot(ref / w - centroid, axis) >= 0.0;
    sign = toward_plus != far ? 1.0 : -1.0;
  } else {
    double near_hi = 1e300, near_lo = 1e300;
    for (const auto& p : own) {
      const double t = glm::dot(p - centroid, axis);
      const bool in_hi = t >= hi - cap_mm, in_lo = t <= lo + cap_mm;
      if (!in_hi && !in_lo) continue;
      double d2 = 1e300;
      for (const auto& q : adjacent_points) d2 = std::min(d2, glm::dot(p - q, p - q));
      if (in_hi) near_hi = std::min(near_hi, d2);
      if (in_lo) near_lo = std::min(near_lo, d2);
    }
    sign = near_hi <= near_lo ? 1.0 : -1.0;
  }
  const double extreme = sign > 0 ? hi : -lo;
  for (std::size_t i = 0; i < own.size(); ++i)
    if (sign * glm::dot(own[i] - centroid, axis) >= extreme - cap_mm)
      patch.points.push_back(own[i]), patch.cut.push_back(own_cut[i]);
  patch.joint_location = centroid + sign * extreme * axis;
  if (patch.points.empty()) patch.reason = "no surface point in the end cap of " + names;
}

// A complete end cap's centre from its free surface alone when its cut faces bias the whole cap's sphere `whole`.
// Cut faces lie against another bone's label, where the separation parted touching bones: inside the joint's ball or
// short of it, they follow the cut, not the bone, and pull the sphere (over the phantom family, the shoulders'
// centres by 0.7 voxel, median, toward the shaft). The free surface's centre is taken when it lies more than twice
// its sd from the whole cap's; otherwise the whole cap, with more points, stands (a cut along a thin joint space
// follows the bone). Completeness stays the whole cap's: a cut on one side narrows the free surface's span on
// complete ends (the bundled sample's left elbow: 134 deg) as on ends cut short.
void free_surface_centre(JointCentreDetail& d, const SphereFitOptions& so, const SphereFitResult& whole) {
  std::vector<glm::dvec3> free;
  for (std::size_t i = 0; i < d.patch.points.size(); ++i)
    if (!d.patch.cut[i]) free.push_back(d.patch.points[i]);
  if (free.size() == d.patch.points.size()) return;
  SphereFitResult f = fit_sphere(free, so);
  d.fit_report["cut_points"] = d.patch.points.size() - free.size();
  d.fit_report["free_surface_fit"] = f.to_json();
  if (!f.estimate.identifiable || !(glm::length(f.estimate.centre - whole.estimate.centre) > 2.0 * f.estimate.sd_mm()))
    return;
  f.estimate.joint = d.spec.joint;
  f.estimate.method = "end_cap_sphere";
  d.fit_report["centre_from"] = "free_surface_fit";
  d.estimate = f.estimate;
}

// A sphere on the end cap of spec's bones (end_cap_patch), within the cap fraction of its kind (ball or hinge);
// unidentifiable with the reason when the cap is no complete bone end: it wraps the end (a half-angle of at least
// ball_cap_min_half_angle_deg or end_cap_min_half_angle_deg) and holds at least end_cap_min_coverage of the face points
// a closed end of the fitted radius would give — a hinge's hemisphere and the cylinder behind it up to the cap's
// length, a ball's hemisphere (a head's neck is narrower than the head); face points per mm^2 of a surface of random
// orientation: 0.5 sum_a 1 / (s_b s_c).
void end_cap_fit(const BoneSeparationResult& separation, const JointSpec& spec, const JointCentreOptions& o,
                 JointCentreDetail& d) {
  const bool ball = spec.kind == JointKind::ball;
  const double cap_fraction = ball ? o.ball_end_cap_fraction : o.hinge_end_cap_fraction;
  const double min_half_angle_deg = ball ? o.ball_cap_min_half_angle_deg : o.end_cap_min_half_angle_deg;
  end_cap_patch(separation, spec, cap_fraction, d.patch);
  if (!d.patch.found()) {
    d.estimate = unidentifiable(spec, "end_cap_sphere", d.patch.reason);
    return;
  }
  SphereFitOptions so = o.sphere;
  so.joint = spec.joint;
  SphereFitResult sr = fit_sphere(d.patch.points, so);
  sr.estimate.joint = spec.joint;
  sr.estimate.method = "end_cap_sphere";
  d.fit = "end_cap_sphere";
  d.fit_report = sr.to_json();
  d.estimate = sr.estimate;
  if (d.estimate.identifiable) {
    const glm::dvec3 sp = separation.labels.geometry.spacing;
    double length = 0.0;
    for (const auto& n : d.patch.bones_used) length = std::max(length, separation.find(n)->length_mm);
    const std::string names = fmt::format("{}", fmt::join(d.patch.bones_used, "+"));
    const double r = sr.radius_mm, cap = cap_fraction * length;
    const double area = 2.0 * 3.14159265358979323846 * r * (ball ? std::min(r, cap) : r + std::max(0.0, cap - r));
    const double density = 0.5 * (1.0 / (sp.y * sp.z) + 1.0 / (sp.x * sp.z) + 1.0 / (sp.x * sp.y));
    const double coverage = static_cast<double>(d.patch.points.size()) / (area * density);
    d.fit_report["end_cap_coverage"] = coverage;
    if (sr.cap_half_angle_deg < min_half_angle_deg || coverage < o.end_cap_min_coverage) {
      d.estimate.identifiable = false;
      d.estimate.reason = fmt::format(
          "the end cap of {} is no complete bone end: it spans {:.0f} deg (at least {:.0f} needed) and holds "
          "{:.0f} % of the surface points of a closed end of radius {:.1f} mm (at least {:.0f} %): the "
          "bone's end is missing from the mask",
          names, sr.cap_half_angle_deg, min_half_angle_deg, 100.0 * coverage, r, 100.0 * o.end_cap_min_coverage);
    } else {
      free_surface_centre(d, so, sr);
    }
  }
  if (!d.estimate.identifiable) d.estimate.covariance = glm::dmat3(unidentified_variance_mm2);
}

// A line through the mean centroid of `names` along their mean main axis (signs aligned with the largest
// bone's). False when none is in the separation.
bool bones_line(const BoneSeparationResult& sep, const std::vector<std::string>& names, glm::dvec3& point,
                glm::dvec3& dir, std::vector<const SeparatedBone*>& used) {
  used.clear();
  for (const auto& n : names)
    if (const SeparatedBone* b = sep.find(n)) used.push_back(b);
  if (used.empty()) return false;
  std::sort(used.begin(), used.end(),
            [](const SeparatedBone* a, const SeparatedBone* b) { return a->volume_mm3 > b->volume_mm3; });
  point = glm::dvec3(0.0), dir = glm::dvec3(0.0);
  double w = 0.0;
  // Equal weights: a joint between two parallel bones (radius and ulna) lies between them, not nearer the larger.
  for (const SeparatedBone* b : used) {
    point += b->centroid, w += 1.0;
    dir += glm::dot(b->main_axis, used[0]->main_axis) >= 0.0 ? b->main_axis : -b->main_axis;
  }
  point /= w;
  if (!(glm::length(dir) > 0.0)) return false;
  dir = glm::normalize(dir);
  return true;
}

double line_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& d) {
  return glm::length(glm::cross(p - a, d));
}

// The crossing of the fitted and adjacent bones' long axes (JointCentreOptions::hinge_axes_fallback).
CentreEstimate axes_crossing(const BoneSeparationResult& sep, const JointSpec& spec, const std::string& why_not) {
  CentreEstimate e;
  e.joint = spec.joint;
  e.method = "hinge_axes_crossing";
  e.covariance = glm::dmat3(unidentified_variance_mm2);
  glm::dvec3 p1, d1, p2, d2;
  std::vector<const SeparatedBone*> own, adj;
  if (!bones_line(sep, spec.bones, p1, d1, own) || !bones_line(sep, spec.adjacent, p2, d2, adj)) {
    e.reason = why_not;
    return e;
  }
  const glm::dvec3 n = glm::cross(d1, d2);
  const double s = glm::length(n);
  if (s < std::sin(15.0 * 3.14159265358979323846 / 180.0)) {
    e.reason = why_not + fmt::format("; the bones' long axes are within 15 deg of parallel ({:.1f} deg): no crossing",
                                     std::asin(std::min(1.0, s)) * 180.0 / 3.14159265358979323846);
    return e;
  }
  // Closest points p1 + t1 d1 and p2 + t2 d2.
  const glm::dvec3 r = p2 - p1;
  const double b = glm::dot(d1, d2), det = 1.0 - b * b;
  const double t1 = (glm::dot(r, d1) - b * glm::dot(r, d2)) / det, t2 = (b * glm::dot(r, d1) - glm::dot(r, d2)) / det;
  const glm::dvec3 q1 = p1 + t1 * d1, q2 = p2 + t2 * d2;
  e.centre = 0.5 * (q1 + q2);
  const double gap = glm::length(q1 - q2);
  // The crossing must lie near both bones' ends, not far along an extrapolated axis, and the axes must pass closer
  // than half the shorter bone's length: a fragment's axis points anywhere (the mask alone of the sample phantom's
  // tucked pose: a 12 mm3 humeral head and a piece holding the distal humerus and forearm gave 86 mm).
  const auto reach = [](const std::vector<const SeparatedBone*>& bones) {
    double r = 0.0;
    for (const SeparatedBone* x : bones) r = std::max(r, x->length_mm);
    return r;
  };
  const double reach_own = reach(own), reach_adj = reach(adj);
  if (std::abs(t1) > reach_own + gap || std::abs(t2) > reach_adj + gap) {
    e.reason = why_not + fmt::format(
                             "; the long axes cross {:.1f} and {:.1f} mm from the bones' centres, beyond "
                             "their ends",
                             std::abs(t1), std::abs(t2));
    return e;
  }
  if (gap > 0.5 * std::min(reach_own, reach_adj)) {
    e.reason =
        why_not + fmt::format("; the long axes pass {:.1f} mm apart, more than half the shorter bone ({:.1f} mm)", gap,
                              std::min(reach_own, reach_adj));
    return e;
  }
  double spread2 = 0.0;
  for (const SeparatedBone* x : own) spread2 += std::pow(line_distance(e.centre, x->centroid, x->main_axis), 2);
  spread2 /= static_cast<double>(own.size() * own.size());
  e.covariance = glm::dmat3(0.25 * gap * gap + spread2);
  e.identifiable = true;
  return e;
}

}  // namespace

std::vector<JointCentreDetail> geometric_joint_centre_details(const BoneSeparationResult& separation,
                                                              const JointCentreOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw ConfigError("joint centres: " + e);
  JointCentreOptions o = options;
  const glm::dvec3 sp = separation.labels.geometry.spacing;
  const double corr_mm = o.correlation_length_voxels * (sp.x + sp.y + sp.z) / 3.0;
  for (double* len :
       {&o.ellipsoid.correlation_length_mm, &o.sphere.correlation_length_mm, &o.hinge.correlation_length_mm})
    if (*len == 0.0) *len = corr_mm;
  std::vector<JointCentreDetail> out;
  for (const JointSpec& spec : options.joints) {
    JointCentreDetail d;
    d.spec = spec;
    const bool ball = spec.kind == JointKind::ball;
    const bool end_cap = (ball ? o.ball_end_cap_fraction : o.hinge_end_cap_fraction) > 0.0;
    // The contact patch and its fit: the ellipsoid (sphere fallback) for a ball, the cylinder for a hinge.
    const auto contact_fit = [&](JointCentreDetail& c) {
      c.patch = articular_patch(separation, spec.bones, spec.adjacent, ball ? o.ball_patch : o.hinge_patch);
      if (!c.patch.found())
        c.estimate = unidentifiable(spec, ball ? "ellipsoid" : "hinge_cylinder", c.patch.reason);
      else if (ball)
        c.estimate = fit_ball(spec, c.patch.points, o, c.fit, c.fit_report);
      else
        c.estimate = fit_hinge_centre(separation, c, o, c.fit, c.fit_report);
    };
    if (!end_cap) {
      contact_fit(d);
    } else {
      end_cap_fit(separation, spec, o, d);
      // An end cap that is no complete bone end (or cannot be taken): the contact patch, as without it.
      if (!d.estimate.identifiable) {
        JointCentreDetail c;
        c.spec = spec;
        contact_fit(c);
        if (c.estimate.identifiable) {
          c.fit_report["end_cap_reason"] = d.estimate.reason;
          d.patch = std::move(c.patch);
          d.estimate = std::move(c.estimate);
          d.fit = c.fit;
          d.fit_report = std::move(c.fit_report);
        } else if (c.patch.found()) {
          d.estimate.reason += fmt::format("; contact {}: {}", ball ? "ellipsoid" : "cylinder", c.estimate.reason);
        } else if (c.patch.reason != d.estimate.reason) {
          d.estimate.reason += "; contact patch: " + c.patch.reason;
        }
      }
    }
    // The crossing of the long axes when there is no end cap: where no contact cylinder fits, and in place of
    // one it fits more tightly (smaller sd; a cylinder on a wrist's contact patch of a few voxels can be 8 mm
    // off with an sd of 3 mm: noise seeds 1, 3 and 4 of the sample phantom).
    const bool capped = d.fit.rfind("end_cap_", 0) == 0;
    if (!ball && o.hinge_axes_fallback && (!d.estimate.identifiable || !capped)) {
      CentreEstimate x = axes_crossing(separation, spec, d.estimate.reason);
      if (x.identifiable && (!d.estimate.identifiable || x.sd_mm() < d.estimate.sd_mm())) {
        d.fit_report = d.estimate.identifiable
                           ? nlohmann::json{{"contact_cylinder_sd_mm", d.estimate.sd_mm()},
                                            {"end_cap_reason", d.fit_report.value("end_cap_reason", "")}}
                           : nlohmann::json{{"contact_fit_reason", d.estimate.reason}};
        d.fit = "axes_crossing";
        d.estimate = x;
      } else if (!d.estimate.identifiable) {
        d.estimate.reason = x.reason;
      }
    }
    if (o.voxel_quantisation && d.estimate.identifiable)
      for (int a = 0; a < 3; ++a) d.estimate.covariance[a][a] += sp[a] * sp[a] / 12.0;
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<CentreEstimate> geometric_joint_centres(const BoneSeparationResult& separation,
                                                    const JointCentreOptions& options) {
  std::vector<CentreEstimate> out;
  for (auto& d : geometric_joint_centre_details(separation, options)) out.push_back(std::move(d.estimate));
  return out;
}

}  // namespace ivorybill::rig
