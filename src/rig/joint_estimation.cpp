#include "rig/joint_estimation.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "core/error.h"
#include "rig/fit_support.h"
#include "rig/functional_joints.h"
#include "rig/wing_plausibility.h"
#include "surface/surface_distance.h"

namespace ivorybill::rig {
namespace {

nlohmann::json vec_json(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

// What joints.json shows of one estimate: an unidentifiable one has centre null and its reason, never a number.
nlohmann::json estimate_json(const CentreEstimate& e) {
  nlohmann::json j;
  j["method"] = e.method;
  j["identifiable"] = e.identifiable;
  j["centre"] = e.identifiable ? vec_json(e.centre) : nlohmann::json(nullptr);
  j["sd_mm"] = e.identifiable ? nlohmann::json(e.sd_mm()) : nlohmann::json(nullptr);
  j["reason"] = e.identifiable ? "" : e.reason.empty() ? "not identifiable" : e.reason;
  return j;
}

// sd (mm) of a registered bone's transform at point p: the translation sd of its centroid and its rotation sd
// times the lever arm, in quadrature.
double pose_sd_at(const TrackedBone& bone, const glm::dvec3& p) {
  const double lever = glm::length(p - bone.centroid);
  const double rotation = bone.registration.rotation_sd_deg * 3.14159265358979323846 / 180.0;
  const double translation = bone.registration.translation_sd_mm;
  return std::sqrt(translation * translation + rotation * rotation * lever * lever);
}

// The wing joints of the table with their geometric fits.
std::vector<JointRecord> fitted_records(const std::vector<JointCentreDetail>& details) {
  std::vector<JointRecord> out;
  for (const JointCentreDetail& d : details) {
    JointRecord r;
    r.joint = d.spec.joint;
    r.origin = JointOrigin::fitted;
    r.kind = d.spec.kind;
    r.geometric = d.estimate;
    r.geometric.joint = d.spec.joint;
    if (r.geometric.method.empty()) r.geometric.method = d.fit.empty() ? "geometric" : d.fit;
    r.fit = d;
    out.push_back(std::move(r));
  }
  return out;
}

// Each wing bone found in the second scan's whole bone surface, from starts about its joint's geometric centre
// carried by its parent's motion (the bone's end nearest to the parent when the centre is not identifiable).
SecondPoseTracking track_second_pose(const BoneSeparationResult& separation, const LabelMap& second_mask,
                                     const std::vector<JointRecord>& records, const JointEstimationOptions& options,
                                     const std::string& second_pose_name) {
  const detail::Stopwatch clock;
  SecondPoseTracking out;
  out.name = second_pose_name;
  const double voxel = surface::distance_voxel_size_mm(separation.labels.geometry);
  out.registration_max_rms_mm =
      options.registration_max_rms_mm.value_or(std::max(voxel, surface::distance_voxel_size_mm(second_mask.geometry)));
  std::map<std::string, glm::dvec3> pivots;
  for (const JointRecord& r : records)
    if (r.geometric.identifiable) pivots[r.joint] = r.geometric.centre;
  PoseTrackingOptions to;
  to.registration = bone_registration_options(voxel, out.registration_max_rms_mm);
  out.tracking = track_bones(separation, second_mask, out.chain, pivots, default_rigid_with_torso(), to);
  out.seconds = clock.ms() / 1e3;
  return out;
}

// The tracked links moving relative to each other at `joint`: the chain's link hanging there (child) and the one
// it hangs from (parent). The shoulder's parent is the torso (the coracoid, which carries the glenoid, is braced
// against the sternum: nearly rigid, thesis 2.3.3); the elbow's child and the wrist's parent the forearm as one
// body. Both empty for a joint the chain does not hold.
std::pair<std::string, std::string> moving_links(const std::vector<TrackingLink>& chain, const std::string& joint) {
  for (const TrackingLink& link : chain)
    if (link.joint == joint) return {link.parent, link.name()};
  return {};
}

// SCoRE (ball) or SARA (hinge) from the two bones' motions between the scans, the prior being the geometric
// centre (it picks the point on a two-pose line), else the midpoint of the bones' centroids.
FunctionalEstimate functional_estimate(const JointRecord& r, const SecondPoseTracking& pose,
                                       const JointEstimationOptions& options) {
  FunctionalEstimate f;
  const std::string method = r.kind == JointKind::ball ? "score" : "sara";
  f.estimate.joint = r.joint;
  f.estimate.method = method;
  std::tie(f.parent_bone, f.child_bone) = moving_links(pose.chain, r.joint);
  if (f.parent_bone.empty() || f.child_bone.empty()) {
    f.estimate.reason =
        fmt::format("{}: functional {} not possible: its bones are not tracked between the scans", r.joint, method);
    return f;
  }
  if (const std::string p = pose.problem(f.parent_bone); !p.empty()) {
    f.estimate.reason = fmt::format("{}: functional {} not possible: parent bone: {}", r.joint, method, p);
    return f;
  }
  if (const std::string p = pose.problem(f.child_bone); !p.empty()) {
    f.estimate.reason = fmt::format("{}: functional {} not possible: child bone: {}", r.joint, method, p);
    return f;
  }
  const TrackedBone& parent = *pose.bone(f.parent_bone);
  const TrackedBone& child = *pose.bone(f.child_bone);
  f.parent_moved = parent.moved, f.child_moved = child.moved;
  FunctionalJointOptions fo;
  fo.joint = r.joint;
  const glm::dvec3 prior = r.geometric.identifiable ? r.geometric.centre : 0.5 * (parent.centroid + child.centroid);
  fo.prior = prior;
  f.prior = r.geometric.identifiable ? "geometric centre" : "midpoint of the two bones' centroids";
  const double sd_p = std::max(pose_sd_at(parent, prior), options.registration_sd_floor_mm);
  const double sd_c = std::max(pose_sd_at(child, prior), options.registration_sd_floor_mm);
  fo.pose_sd_mm = f.pose_sd_mm = std::sqrt(sd_p * sd_p + sd_c * sd_c);
  const std::vector<RigidTransform> pa = {RigidTransform{}, parent.registration.transform};
  const std::vector<RigidTransform> pb = {RigidTransform{}, child.registration.transform};
  const detail::Stopwatch clock;
  try {
    if (r.kind == JointKind::ball) {
      const ScoreResult sc = score_centre(pa, pb, fo);
      f.estimate = sc.estimate;
      if (sc.line_only) f.line_direction = sc.line_direction;
      f.fit_report = sc.to_json();
    } else {
      const SaraResult sa = sara_axis(pa, pb, fo);
      if (sa.identifiable) {
        f.estimate = sa.line_estimate();
        f.estimate.identifiable = false;  // a line, not a point
        f.estimate.reason = fmt::format(
            "{}: SARA gives the hinge axis (a line); the point on it nearest the {} is reported", r.joint, f.prior);
        f.line_direction = sa.axis;
      } else {
        f.estimate.identifiable = false;
        f.estimate.reason = sa.reason;
        f.estimate.covariance = glm::dmat3(unidentified_variance_mm2);
      }
      f.fit_report = sa.to_json();
    }
    f.ran = true;
  } catch (const Error& e) {
    f.estimate.identifiable = false;
    f.estimate.reason = fmt::format("{}: functional {} failed: {}", r.joint, method, e.what());
  }
  f.fit_ms = clock.ms();
  f.estimate.joint = r.joint;
  f.estimate.method = method;
  if (f.line_direction)
    f.sd_across_mm = sd_across(f.estimate.covariance, *f.line_direction);
  else if (f.estimate.identifiable)
    f.sd_across_mm = f.estimate.sd_mm();
  return f;
}

// A hinge whose geometric fit found no condyles: the functional axis leaves the centre's place along it open. The
// midpoint of the two bones' closest ends stands in, with an sd of sd_mm along the axis and nothing across it, so
// the joint gets a centre that says how uncertain it is along the axis. Unset when a bone is not in the separation.
std::optional<CentreEstimate> bone_end_prior(const BoneSeparationResult& separation, const FunctionalEstimate& f,
                                             const std::string& joint, double sd_mm) {
  auto ends = [&](const std::vector<std::string>& bones) {
    std::vector<glm::dvec3> out;
    for (const std::string& name : bones)
      if (const SeparatedBone* b = separation.find(name))
        for (const double half : {-0.5, 0.5}) out.push_back(b->centroid + half * b->length_mm * b->main_axis);
    return out;
  };
  double best = INFINITY;
  glm::dvec3 mid(0.0);
  for (const glm::dvec3& a : ends(f.parent_moved))
    for (const glm::dvec3& b : ends(f.child_moved))
      if (const double d = glm::length(a - b); d < best) best = d, mid = 0.5 * (a + b);
  if (!std::isfinite(best)) return std::nullopt;
  const glm::dvec3 d = *f.line_direction;
  CentreEstimate prior;
  prior.joint = joint;
  prior.method = "bone-end prior";
  prior.centre = mid;
  prior.covariance =
      sd_mm * sd_mm * glm::outerProduct(d, d) + unidentified_variance_mm2 * (glm::dmat3(1.0) - glm::outerProduct(d, d));
  prior.reason = "along the hinge axis only";
  return prior;
}

}  // namespace

// Each input floored to combine_sd_floor_mm before the weighting (joint_estimation.h).
std::string combine_joint_estimates(JointRecord& r, const BoneSeparationResult& separation,
                                    const JointEstimationOptions& options) {
  if (!r.functional || !r.functional->ran) {
    r.combined = r.geometric;
    r.combination = {{"inputs", {"geometric"}}};
    return "";
  }
  FunctionalEstimate& f = *r.functional;
  const double floor_mm = options.combine_sd_floor_mm;
  std::vector<CentreEstimate> inputs = {with_sd_floor(r.geometric, floor_mm), with_sd_floor(f.estimate, floor_mm)};
  std::vector<std::string> names = {"geometric", f.estimate.method};
  CombinedEstimate ce = combine_estimates(inputs, r.joint);
  // Hinges only: the closest ends of the humerus and the torso are no shoulder (the sternum's end lies tens of mm
  // from it, and a folded humerus's distal end can be the nearer one: on noise seed 6 that prior put the left
  // shoulder 24 voxels off with an sd of 3 mm). A ball whose head gave no centre stays a line, reported so.
  if (!ce.estimate.identifiable && r.kind == JointKind::hinge && f.line_direction && options.hinge_prior_sd_mm > 0.0)
    if (const auto prior = bone_end_prior(separation, f, r.joint, options.hinge_prior_sd_mm)) {
      inputs.push_back(*prior);
      CombinedEstimate with_prior = combine_estimates(inputs, r.joint);
      if (with_prior.estimate.identifiable) {
        ce = std::move(with_prior);
        names.push_back("bone-end prior along the axis");
        f.bone_end_prior = prior->centre;
        f.bone_end_prior_sd_mm = options.hinge_prior_sd_mm;
      }
    }
  r.combined = ce.estimate;
  r.combined.method = f.bone_end_prior ? "combined (functional axis, bone-end prior along it)" : "combined";
  if (!r.combined.identifiable && r.combined.reason.empty())
    r.combined.reason = "neither estimate determines every direction";
  if (!r.combined.identifiable && r.combined.reason.rfind(r.joint, 0) != 0)
    r.combined.reason = r.joint + ": " + r.combined.reason;
  r.combination = ce.to_json();
  r.combination["inputs"] = names;
  if (ce.consistent) return "";
  return fmt::format("{}: geometric and functional estimates disagree (chi2 {:.1f} over {} dof)", r.joint, ce.chi2,
                     ce.dof);
}

std::string JointEstimationOptions::validate() const {
  if (const std::string p = geometric.validate(); !p.empty()) return p;
  if (registration_max_rms_mm && !(*registration_max_rms_mm > 0.0))
    return fmt::format("registration_max_rms_mm {} must be > 0", *registration_max_rms_mm);
  const std::pair<const char*, double> floors[] = {{"registration_sd_floor_mm", registration_sd_floor_mm},
                                                   {"combine_sd_floor_mm", combine_sd_floor_mm},
                                                   {"hinge_prior_sd_mm", hinge_prior_sd_mm}};
  for (const auto& [name, v] : floors)
    if (!(v >= 0.0) || !std::isfinite(v)) return fmt::format("{} {} must be finite and >= 0", name, v);
  return "";
}

nlohmann::json FunctionalEstimate::to_json(const PoseTrackingResult& tracking) const {
  nlohmann::json j = estimate_json(estimate);
  if (line_direction) {
    j["determined"] = "line";
    j["line_point"] = vec_json(estimate.centre);
    j["line_direction"] = vec_json(*line_direction);
    j["sd_across_mm"] = sd_across_mm;
  } else {
    j["determined"] = estimate.identifiable ? "point" : "nothing";
  }
  j["fit_ms"] = fit_ms;
  nlohmann::json details = nlohmann::json::object();
  const auto parent = tracking.bones.find(parent_bone), child = tracking.bones.find(child_bone);
  if (parent != tracking.bones.end() && child != tracking.bones.end() && parent->second.ok && child->second.ok) {
    details["parent_bone"] = parent_bone;
    details["child_bone"] = child_bone;
    details["parent_registration"] = parent->second.registration.to_json();
    details["child_registration"] = child->second.registration.to_json();
    details["pose_sd_mm"] = pose_sd_mm;
    details["prior"] = prior;
    if (!fit_report.is_null()) details[estimate.method] = fit_report;
    if (bone_end_prior)
      details["bone_end_prior"] = {{"point", vec_json(*bone_end_prior)}, {"sd_along_axis_mm", bone_end_prior_sd_mm}};
  }
  j["details"] = details;
  return j;
}

std::string JointRecord::kind_name() const { return origin == JointOrigin::rule ? "rule" : to_string(kind); }

std::string SecondPoseTracking::problem(const std::string& link) const {
  const TrackedBone* b = bone(link);
  if (!b) return "its bones are not tracked between the scans";
  if (b->ok) return "";
  return fmt::format("{} not found in {}: {}", link, name, b->reason);
}

const TrackedBone* SecondPoseTracking::bone(const std::string& link) const {
  const auto it = tracking.bones.find(link);
  return it == tracking.bones.end() ? nullptr : &it->second;
}

const JointRecord* JointEstimation::find(const std::string& joint) const {
  for (const JointRecord& r : joints)
    if (r.joint == joint) return &r;
  return nullptr;
}

std::map<std::string, glm::dvec3> JointEstimation::centres() const {
  std::map<std::string, glm::dvec3> out;
  for (const JointRecord& r : joints)
    if (r.combined.identifiable) out[r.joint] = r.combined.centre;
  return out;
}

std::map<std::string, glm::dvec3> JointEstimation::rig_centres() const {
  std::map<std::string, glm::dvec3> out = centres();
  if (root) out["root"] = *root;
  return out;
}

std::vector<std::string> JointEstimation::unidentifiable() const {
  std::vector<std::string> out;
  for (const JointRecord& r : joints)
    if (!r.combined.identifiable) out.push_back(r.joint);
  return out;
}

std::vector<BoneLength> JointEstimation::bone_lengths() const {
  std::vector<BoneLength> out;
  struct Span {
    const char *bone, *from, *to;
  };
  const Span spans[] = {{"humerus", "shoulder", "elbow"}, {"radius", "elbow", "wrist"}};
  for (const std::string side : {"l_", "r_"})
    for (const auto& [bone, from, to] : spans) {
      const JointRecord* a = find(side + from);
      const JointRecord* z = find(side + to);
      if (!a || !z || !a->combined.identifiable || !z->combined.identifiable) continue;
      const glm::dvec3 v = z->combined.centre - a->combined.centre;
      BoneLength b{side + bone, side + from, side + to, glm::length(v), 0.0};
      const glm::dvec3 d = b.length_mm > 0.0 ? v / b.length_mm : glm::dvec3(0.0);
      b.sd_mm = std::sqrt(std::max(0.0, glm::dot(d, (a->combined.covariance + z->combined.covariance) * d)));
      out.push_back(b);
    }
  return out;
}

std::map<std::string, glm::dvec3> JointEstimation::second_pose_centres() const {
  std::map<std::string, glm::dvec3> out;
  if (!second_pose) return out;
  for (const JointRecord& r : joints) {
    if (!r.combined.identifiable) continue;
    const std::string parent = moving_links(second_pose->chain, r.joint).first;
    const TrackedBone* b = parent.empty() ? nullptr : second_pose->bone(parent);
    if (b && b->ok) out[r.joint] = b->registration.transform.apply(r.combined.centre);
  }
  return out;
}

nlohmann::json JointEstimation::to_json() const {
  nlohmann::json joints_json = nlohmann::json::object(), fits = nlohmann::json::object();
  for (const JointRecord& r : joints) {
    nlohmann::json j = estimate_json(r.combined);
    j["kind"] = r.kind_name();
    j["geometric"] = estimate_json(r.geometric);
    j["combined"] = estimate_json(r.combined);  // the same as the top-level centre
    j["functional"] = r.functional && second_pose ? r.functional->to_json(second_pose->tracking) : nlohmann::json();
    j["combination"] = r.combination;
    joints_json[r.joint] = j;
    if (r.fit) fits[r.joint] = r.fit->to_json();
  }
  nlohmann::json lengths = nlohmann::json::object();
  for (const BoneLength& b : bone_lengths())
    lengths[b.bone] = {{"length_mm", b.length_mm}, {"sd_mm", b.sd_mm}, {"from", b.from}, {"to", b.to}};
  return {{"joints", joints_json}, {"bone_lengths", lengths}, {"fits", fits}};
}

JointEstimation estimate_joints(const BoneSeparationResult& separation, const LabelMap* second_pose_mask,
                                const JointEstimationOptions& options, const ProgressCallback& progress,
                                const std::string& second_pose_name) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw ConfigError("joint estimation: " + problem);
  JointEstimation out;

  const detail::Stopwatch geometric_clock;
  out.joints = fitted_records(geometric_joint_centre_details(separation, options.geometric));
  out.geometric_ms = geometric_clock.ms();
  report_progress(progress, "geometric joint centres", 0.2);

  if (second_pose_mask) {
    out.second_pose = track_second_pose(separation, *second_pose_mask, out.joints, options, second_pose_name);
    report_progress(progress, "bones tracked into the second pose", 0.9);
    for (JointRecord& r : out.joints) r.functional = functional_estimate(r, *out.second_pose, options);
  }

  std::vector<CentreEstimate*> combined;
  for (JointRecord& r : out.joints) {
    if (std::string w = combine_joint_estimates(r, separation, options); !w.empty())
      out.warnings.push_back(std::move(w));
    r.combined.joint = r.joint;
    combined.push_back(&r.combined);
  }
  for (std::string& w : withdraw_implausible_wings(combined, separation.axes.body_length_mm))
    out.warnings.push_back(std::move(w));

  const detail::Stopwatch rule_clock;
  for (CentreEstimate& e : rule_joint_centres(separation, options.rules)) {
    JointRecord r;
    r.joint = e.joint;
    r.origin = JointOrigin::rule;
    r.geometric = r.combined = std::move(e);
    r.combination = {{"inputs", {"rule"}}};
    out.joints.push_back(std::move(r));
  }
  out.rule_ms = rule_clock.ms();

  for (const char* torso : {"sternum", "thoracic_spine"})
    if (const SeparatedBone* b = separation.find(torso)) {
      out.root = b->centroid;
      out.root_source = fmt::format("centroid of the {} piece", torso);
      break;
    }
  report_progress(progress, "joint centres", 1.0);
  return out;
}

}  // namespace ivorybill::rig
