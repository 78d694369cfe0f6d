// Stage `rig`: the bone mask split into named bones (rig/bone_separation.h), the geometric joint centres
// of the wings (rig/joint_centres.h), with a second scan in another pose the functional estimates
// (each wing bone rigidly registered between the poses, rig/rigid_registration.h; SCoRE for the shoulder,
// SARA for the elbow and wrist, rig/functional_joints.h) combined with the geometric ones by their
// covariances (rig/centre_estimate.h), and the skeleton rig (rig/rig_model.h).
// Outputs: bones.json (the separation: names, volumes, missing bones), bones.seg.nrrd (its label map as a 3D
// Slicer segmentation), bones/<name>.vtp (each named bone's surface), second_pose_bones.seg.nrrd (the second scan's
// voxels each found bone explains), report/rig_second_pose.png (them, drawn), second_pose_joints.mrk.json (the
// joint centres carried into the second scan by their parent bones), joints.json (every joint of the
// table with its geometric, functional and combined estimates; "centre" is the combined one; an
// unidentifiable estimate has centre null and its reason, never a number), joints.mrk.json (the
// identifiable centres as 3D Slicer markups), rig.json when the rig can be built, and report/rig_joints.png
// (bones coloured per bone, joint centres as spheres of radius sd, dorsal view).
// The rig's root: no fit gives it; it is the centroid of the sternum piece (the thoracic spine's when the
// sternum is not found), the torso's centre of the bone mass, documented in docs/rig.md.
// Second pose: its scan is read, its bone mask made as the bone_mask stage makes it (masks.h, the same
// threshold from "thresholds"; the mask options are this stage's second_pose_* options, which must be set
// as bone_mask's), and each wing bone of the first scan is found in it by registration against its whole bone
// surface, down the chain from the sternum (rig/pose_tracking.h; the second scan is not separated into
// bones: its opened joints leave no gaps at 1 mm voxels). Two poses give one relative rotation per joint, which
// fixes only its axis: the functional estimate is a line (reported with centre null, the line's point
// nearest the geometric centre and its direction), which the combination uses across the axis.
// Uses the "symmetry_plane" artifact as the midsagittal plane when a symmetry stage ran before.
// Units: mm, LPS (the first scan's frame).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/label_boxes.h"
#include "core/plane.h"
#include "io/mesh_writer.h"
#include "io/slicer_markups.h"
#include "io/slicer_segmentation.h"
#include "io/volume_reader.h"
#include "pipeline/stages/masks.h"
#include "pipeline/stages/stages.h"
#include "qa/headless_display.h"
#include "qa/joint_render.h"
#include "rig/articular_patches.h"
#include "rig/rule_joints.h"
#include "rig/bone_separation.h"
#include "rig/pneumatic_cavities.h"
#include "rig/pose_tracking.h"
#include "rig/functional_joints.h"
#include "rig/joint_centres.h"
#include "rig/rig_model.h"
#include "rig/wing_plausibility.h"
#include "rig/rigid_registration.h"
#include "surface/isosurface.h"
#include "surface/smoothing.h"
#include "surface/surface_distance.h"
#include "surface/voxel_surface.h"
#include "volume/crop.h"

namespace ivorybill::pipeline::stages {
namespace {

using clock_type = std::chrono::steady_clock;
double ms_since(clock_type::time_point t) { return std::chrono::duration<double, std::milli>(clock_type::now() - t).count(); }

nlohmann::json vec_json(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

// Named joint centres of the phantom's truth document (joints[].name, centre_mm).
std::map<std::string, glm::dvec3> truth_joints(const nlohmann::json& truth) {
  std::map<std::string, glm::dvec3> out;
  if (!truth.contains("joints")) return out;
  for (const auto& j : truth.at("joints")) {
    if (!j.contains("name") || !j.contains("centre_mm")) continue;
    const auto& c = j.at("centre_mm");
    out[j.at("name").get<std::string>()] = {c.at(0).get<double>(), c.at(1).get<double>(), c.at(2).get<double>()};
  }
  return out;
}

std::vector<rig::BoneSeed> read_seeds(const std::string& file) {
  std::vector<rig::BoneSeed> seeds;
  if (!file.empty())
    for (const auto& p : io::read_slicer_markups(file)) seeds.push_back({p.label, p.position});
  return seeds;
}

// The surface of the voxels labelled `label` within their box (voxel indices) grown by 2 voxels
// (surface::voxel_set_surface: vertices where bone_surface_points puts the points).
TriMesh label_mesh(const LabelMap& labels, std::uint8_t label, const std::array<std::int64_t, 3>& lo,
                   const std::array<std::int64_t, 3>& hi) {
  return surface::voxel_set_surface(labels.geometry, {lo[0] - 2, lo[1] - 2, lo[2] - 2}, {hi[0] + 2, hi[1] + 2, hi[2] + 2},
                                    [&](std::int64_t, std::int64_t, std::int64_t, std::size_t v) {
                                      return labels.voxels[v] == label;
                                    });
}

// A bone's name in pictures and segmentations: its own, or "unnamed_<label>".
std::string display_name(const rig::SeparatedBone& b) {
  return b.name.empty() ? fmt::format("unnamed_{}", b.label) : b.name;
}

// Each separated bone's surface (voxel faces, then lightly smoothed with its volume kept) with the name and colour
// it has in the picture and in bones.seg.nrrd: named bones a categorical colour each, unnamed pieces grey.
struct NamedBoneMesh {
  std::uint8_t label = 0;
  std::string name;  // the bone's name, or "unnamed_<label>"
  glm::dvec3 colour{0.75};
  TriMesh mesh;
};
std::vector<NamedBoneMesh> named_bone_meshes(const rig::BoneSeparationResult& sep) {
  std::vector<NamedBoneMesh> out;
  surface::SmoothingOptions so;
  so.iterations = 20;
  for (const auto& b : sep.bones) {
    NamedBoneMesh m;
    m.label = b.label;
    m.name = display_name(b);
    m.colour = b.name.empty() ? glm::dvec3(0.75) : qa::categorical_colour(out.size());
    try {
      m.mesh = surface::smooth_mesh(label_mesh(sep.labels, b.label, b.bbox_min, b.bbox_max), so);
    } catch (const InvalidInputError&) {
      continue;  // a piece too small to give a surface
    }
    out.push_back(std::move(m));
  }
  return out;
}

// The same for the second scan's labels from pose tracking (the first scan's label numbers), each bone in the colour
// it has in `first`.
std::vector<NamedBoneMesh> tracked_bone_meshes(const LabelMap& labels, const std::vector<NamedBoneMesh>& first) {
  const std::array<VoxelBox, 256> box = label_boxes(labels);
  std::vector<NamedBoneMesh> out;
  for (const NamedBoneMesh& f : first) {
    if (box[f.label].empty()) continue;
    NamedBoneMesh m{f.label, f.name, f.colour, {}};
    try {
      m.mesh = label_mesh(labels, f.label, box[f.label].lo, box[f.label].hi);
    } catch (const InvalidInputError&) {
      continue;
    }
    out.push_back(std::move(m));
  }
  return out;
}

// `file`: `labels` (the separation's labels) as a 3D Slicer segmentation, one segment per bone present, coloured
// as the bone of that name in `meshes` (grey when it has none there).
void write_bone_segmentation(StageContext& c, const LabelMap& labels, const rig::BoneSeparationResult& sep,
                             const std::vector<NamedBoneMesh>& meshes, const std::string& file) {
  std::map<std::string, glm::dvec3> colour;
  for (const auto& m : meshes) colour[m.name] = m.colour;
  std::array<bool, 256> present{};
  for (const std::uint8_t v : labels.voxels) present[v] = true;
  std::vector<io::Segment> segments;
  for (const auto& b : sep.bones) {
    if (!present[b.label]) continue;
    const std::string name = display_name(b);
    const auto it = colour.find(name);
    segments.push_back({name, b.label, it == colour.end() ? glm::dvec3(0.75) : it->second});
  }
  io::write_segmentation_nrrd(c.run_dir.output_path(file), labels, segments);
  c.run_dir.record_output(file);
}

// bones.seg.nrrd and bones/<name>.<format> for the named bones.
void write_bone_outputs(StageContext& c, const rig::BoneSeparationResult& sep, const std::vector<NamedBoneMesh>& meshes) {
  write_bone_segmentation(c, sep.labels, sep, meshes, "bones.seg.nrrd");
  const std::string format = c.options.text("bone_mesh_format");
  if (format == "none") return;
  const io::MeshFormat f = io::parse_mesh_format(format);
  for (const auto& m : meshes) {
    if (sep.bones[m.label - 1].name.empty()) continue;  // unnamed fragments: in bones.seg.nrrd only
    const std::string name = "bones/" + m.name + "." + format;
    io::write_mesh(c.run_dir.output_path(name), m.mesh, f,
                   {{"units", "mm"}, {"frame", "LPS"}, {"bone", m.name}, {"label", std::to_string(m.label)}});
    c.run_dir.record_output(name);
  }
}

// "a+b" names the union of bones a and b (moved as one body: the radius and ulna of a forearm, whose split
// between them differs between two scans more than their union does).
std::vector<std::string> split_plus(const std::string& name) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t p; (p = name.find('+', start)) != std::string::npos; start = p + 1) out.push_back(name.substr(start, p - start));
  out.push_back(name.substr(start));
  return out;
}

// The functional half of a joint: the tracked bones that move relative to each other there — the chain's link
// hanging at the joint (child) and the link it hangs from (parent). The shoulder's parent is the torso: the
// coracoid, which carries the glenoid, is braced against the sternum (nearly rigid, thesis 2.3.3); the elbow's
// child and the wrist's parent the radius and ulna as one body. Empty names for a joint the chain does not hold.
struct FunctionalSpec {
  std::string parent;
  std::string child;
};
FunctionalSpec functional_spec(const std::vector<rig::TrackingLink>& chain, const std::string& joint) {
  for (const rig::TrackingLink& link : chain)
    if (link.joint == joint) return {link.parent, link.name()};
  return {};
}

// A bone's motion from the first pose to the second, registered once and shared by the joints.
struct BoneMotion {
  bool ok = false;
  std::string reason;  // why not (bone missing in a pose, registration failed)
  rig::RigidRegistrationResult registration;
  glm::dvec3 centroid{0.0};  // first pose, mm
};

struct SecondPose {
  std::string file;
  std::vector<rig::TrackingLink> chain = rig::default_wing_chain();  // the bones found in it, parents first
  std::map<std::string, BoneMotion> motions;  // by tracking link name, one per link of `chain`
  nlohmann::json tracking = nlohmann::json::object();
  LabelMap labels;  // the second scan's voxels each found bone explains (the first scan's label numbers)
  double seconds_read = 0, seconds_mask = 0, seconds_track = 0;
  double registration_ms_total = 0, registration_ms_max = 0;
  double registration_max_rms_mm = 0;  // the limit applied
  nlohmann::json mask_metrics = nlohmann::json::object();
};

// sd (mm) of a registered bone's transform at point p: translation sd of its centroid and its rotation sd
// times the lever arm.
double pose_sd_at(const BoneMotion& m, const glm::dvec3& p) {
  const double lever = glm::length(p - m.centroid);
  const double rot = m.registration.rotation_sd_deg * 3.14159265358979323846 / 180.0;
  return std::sqrt(m.registration.translation_sd_mm * m.registration.translation_sd_mm + rot * rot * lever * lever);
}

struct JointResult {
  std::string joint;
  rig::CentreEstimate geometric;
  // Functional: the line (two poses) or point estimate; `functional_ran` false when it could not run.
  bool functional_ran = false;
  rig::CentreEstimate functional;
  std::optional<glm::dvec3> line_direction;  // when the functional estimate is a line
  double functional_sd_across_mm = 0.0;      // sd across the line (or sd of the point)
  nlohmann::json functional_report;          // SCoRE / SARA report, bones and registrations
  double fit_ms = 0.0;
  rig::CentreEstimate combined;
  nlohmann::json combination;  // chi2, consistency
};

nlohmann::json estimate_json(const rig::CentreEstimate& e, const std::string& method) {
  nlohmann::json j;
  j["method"] = e.method.empty() ? method : e.method;
  j["identifiable"] = e.identifiable;
  if (e.identifiable) {
    j["centre"] = vec_json(e.centre);
    j["sd_mm"] = e.sd_mm();
    j["reason"] = "";
  } else {
    j["centre"] = nullptr;
    j["sd_mm"] = nullptr;
    j["reason"] = e.reason.empty() ? "not identifiable" : e.reason;
  }
  return j;
}

// Largest sd across a line of direction d (mm): the covariance projected onto the plane normal to d.
double sd_across(const glm::dmat3& cov, const glm::dvec3& d) {
  const glm::dmat3 p = glm::dmat3(1.0) - glm::outerProduct(d, d);
  const glm::dmat3 c = p * cov * p;
  // Largest eigenvalue of a symmetric PSD 3x3 by power iteration (enough for a report number).
  glm::dvec3 v = glm::normalize(glm::cross(d, std::abs(d.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0)));
  double lambda = 0.0;
  for (int i = 0; i < 50; ++i) {
    const glm::dvec3 w = c * v;
    lambda = glm::length(w);
    if (lambda <= 0.0) return 0.0;
    v = w / lambda;
  }
  return std::sqrt(lambda);
}

// The estimate with every determined direction's sd raised to at least floor_mm (eigenvalues of the
// covariance clamped from below; undetermined directions keep their variance).
rig::CentreEstimate with_sd_floor(rig::CentreEstimate e, double floor_mm) {
  if (floor_mm <= 0.0) return e;
  const glm::dmat3& c = e.covariance;
  // Jacobi eigen-decomposition of the symmetric 3x3 covariance.
  double a[3][3], v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = c[j][i];
  for (int sweep = 0; sweep < 50; ++sweep) {
    double off = std::abs(a[0][1]) + std::abs(a[0][2]) + std::abs(a[1][2]);
    if (off < 1e-14 * (std::abs(a[0][0]) + std::abs(a[1][1]) + std::abs(a[2][2]) + 1e-300)) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        const double theta = 0.5 * (a[q][q] - a[p][p]) / a[p][q];
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double cs = 1.0 / std::sqrt(t * t + 1.0), sn = t * cs;
        for (int k = 0; k < 3; ++k) {  // A <- A J (columns p, q)
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = cs * akp - sn * akq, a[k][q] = sn * akp + cs * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- J^T A (rows p, q)
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = cs * apk - sn * aqk, a[q][k] = sn * apk + cs * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = cs * vkp - sn * vkq, v[k][q] = sn * vkp + cs * vkq;
        }
      }
  }
  glm::dmat3 out(0.0);
  for (int i = 0; i < 3; ++i) {
    const double lambda = std::max(a[i][i], floor_mm * floor_mm);
    const glm::dvec3 u(v[0][i], v[1][i], v[2][i]);
    out += lambda * glm::outerProduct(u, u);
  }
  e.covariance = out;
  return e;
}

// The separation options the stage exposes (rig/bone_separation.h has the rest at their defaults).
rig::BoneSeparationOptions separation_options(const ResolvedOptions& o) {
  rig::BoneSeparationOptions s;
  s.max_hole_mm3 = o.number("max_hole_mm3");
  s.thickness_jump_ratio = o.number("thickness_jump_ratio");
  s.min_split_depth_voxels = o.number("min_split_depth_voxels");
  return s;
}

// The bone mask with its pneumatic cavities filled (rig/pneumatic_cavities.h), over the mask's own (cropped) grid.
LabelMap with_pneumatic_cavities(const Volume& hu, const LabelMap& mask, bool fill, nlohmann::json& metrics) {
  if (!fill) return mask;
  const Volume part = hu.geometry.same_grid(mask.geometry) ? hu : volume::crop(hu, volume::box_in(hu.geometry, mask.geometry));
  rig::PneumaticCavityOptions o;
  o.wall_voxels = 3;  // the cortex straddles voxels; measured on the sample phantom (docs/rig.md)
  rig::PneumaticCavityResult r = rig::fill_pneumatic_cavities(part, mask, o);
  metrics = r.to_json();
  return std::move(r.mask);
}

// Bone lengths between fitted joint centres: the humerus (shoulder to elbow) and radius (elbow to wrist) of each
// wing, as the phantom's truth and Gatesy & Middleton's tables measure them [REFERENCE_VALUES.md]. The sd is the
// two centres' uncertainty along the bone: sqrt(d^T (C_a + C_b) d).
struct BoneSpan {
  std::string bone, from, to;
};
std::vector<BoneSpan> bone_spans() {
  std::vector<BoneSpan> out;
  for (const std::string s : {"l_", "r_"}) {
    out.push_back({s + "humerus", s + "shoulder", s + "elbow"});
    out.push_back({s + "radius", s + "elbow", s + "wrist"});
  }
  return out;
}
nlohmann::json bone_lengths_json(const std::map<std::string, rig::CentreEstimate>& centre_of) {
  nlohmann::json out = nlohmann::json::object();
  for (const BoneSpan& b : bone_spans()) {
    const auto a = centre_of.find(b.from), z = centre_of.find(b.to);
    if (a == centre_of.end() || z == centre_of.end() || !a->second.identifiable || !z->second.identifiable) continue;
    const glm::dvec3 v = z->second.centre - a->second.centre;
    const double length = glm::length(v);
    const glm::dvec3 d = length > 0.0 ? v / length : glm::dvec3(0.0);
    const double var = glm::dot(d, (a->second.covariance + z->second.covariance) * d);
    out[b.bone] = {{"length_mm", length}, {"sd_mm", std::sqrt(std::max(0.0, var))}, {"from", b.from}, {"to", b.to}};
  }
  return out;
}

}  // namespace

StageDefinition rig_stage() {
  StageDefinition s;
  s.name = "rig";
  s.version = 8;  // 3: pneumatic cavities, holes and thickness jumps in the separation; 4: ball_contact_mm;
                  // 5: bones.seg.nrrd and per-bone meshes; 6: the second pose's bones found by pose tracking;
                  // 7: least twist for a hinge's round child, registration limits of one voxel and three
                  // quarters overlap, metacarpal pieces, scapula along the column, implausible wings withdrawn;
                  // 8: neck and synsacrum cut from a one-piece column, rule joints (neck, tail, digits, legs,
                  // end sites)
  s.summary =
      "bones separated and named, geometric (and with a second pose functional and combined) joint centres "
      "of the wings, the other joints placed by rules, skeleton rig -> bones.json, joints.json, joints.mrk.json, rig.json, report/rig_joints.png";
  s.consumes = {"bone_mask", "thresholds", "volume"};
  s.optional_consumes = {"symmetry_plane"};  // the midsagittal plane when a symmetry stage ran
  s.produces = {};
  s.options = {
      input_path_option("landmarks",
                        "3D Slicer markups (.mrk.json or .fcsv), one point inside each bone named as the "
                        "bone (l_humerus, ...); empty: bones named automatically"),
      input_path_option("second_pose",
                        "a scan of the specimen in another pose (same formats as the input): each wing bone is "
                        "registered between the poses and SCoRE/SARA estimates are combined with the geometric "
                        "ones; empty: geometric fits only"),
      number_option("second_pose_min_island_mm3", 5.0, 0, 1e9, "mm3",
                    "the second pose's bone mask: as bone_mask.min_island_mm3 (set it the same)"),
      optional_number_option("second_pose_thin_cortex_low_hu", -1024, 3071, "HU",
                             "the second pose's bone mask: as bone_mask.thin_cortex_low_hu (set it the same)"),
      optional_number_option("registration_max_rms_mm", 0.01, 20.0, "mm",
                             "a bone registration whose final RMS point-to-plane distance exceeds this has failed; "
                             "empty: one voxel of the coarser scan (the geometric mean of its spacings)"),
      number_option("registration_sd_floor_mm", 0.25, 0.0, 10.0, "mm",
                    "smallest sd of a registered bone's position at the joint (the voxel quantisation of both "
                    "scans' masks, which the registration's own covariance does not see)"),
      number_option("combine_sd_floor_mm", 0.6, 0.0, 10.0, "mm",
                    "in the combination, no determined direction of an estimate has an sd below this (half a "
                    "voxel of the sample scan: fits to voxel-face points are not more certain than the grid)"),
      number_option("hinge_prior_sd_mm", 3.0, 0.0, 50.0, "mm",
                    "a hinge whose geometric fit found no condyles: its centre along the functional axis from the "
                    "midpoint of the bones' closest ends, with this sd (about the half-width of a condyle pair [E]; "
                    "0: no centre for such a hinge)"),
      boolean_option("pneumatic_cavities", true,
                     "fill enclosed air walled brighter than flesh and tied to bone into the bone mask (a pneumatized "
                     "humerus's 0.6 mm cortex is 150-300 HU at 1 mm voxels; without it the bone falls apart)"),
      number_option("max_hole_mm3", 100.0, 0.0, 1e6, "mm3",
                    "bone separation: enclosed holes of the bone mask up to this size are bone (0: none filled)"),
      number_option("thickness_jump_ratio", 0.7, 0.0, 0.99, "",
                    "bone separation: split where the local thickness drops below this fraction of the thicker "
                    "side's (a thin blade or a folded forearm against the humerus; 0: no such split)"),
      number_option("min_split_depth_voxels", 0.6, 0.0, 10.0, "voxels",
                    "bone separation: a constriction splits when the thinner side's thickness exceeds the saddle's "
                    "by this many voxel sizes"),
      number_option("contact_mm", 4.0, 0.1, 50.0, "mm",
                    "hinges: a bone surface point within this distance of the adjacent bone faces the joint"),
      number_option("ball_contact_mm", 6.0, 0.1, 50.0, "mm",
                    "ball joints (shoulder): the humeral head's patch, points within this distance of the girdle "
                    "bones; wide enough to take most of the head (sample phantom, shoulders from the truth: 4 mm "
                    "1.62/1.41 mm, 6 mm 1.00/1.12, 8 mm 0.87/0.65; on the coarser tiny preset 7 mm already reaches "
                    "past the head, l_shoulder 5.4 mm)"),
      number_option("end_radius_mm", 10.0, 0.0, 200.0, "mm",
                    "only contact within this distance of the bones' closest ends (0: no limit)"),
      boolean_option("omit_missing_joints", true,
                     "build the rig without the joints whose centres are missing (false: a missing joint is an error)"),
      choice_option("mirror", "none", {"none", "left_from_right", "right_from_left"},
                    "replace one side of the rig by the mirror image of the other across the midsagittal plane "
                    "(the real left wing held lead and damage: left_from_right)"),
      choice_option("bone_mesh_format", "vtp", {"vtp", "stl", "ply", "obj", "off", "none"},
                    "each named bone's surface written as bones/<name>.<format> (mm, LPS); none: only bones.seg.nrrd"),
      boolean_option("picture", true, "render report/rig_joints.png (needs a display; skipped with a warning without)"),
  };
  s.estimate = [](EstimateContext& c) {
    // The second scan: its int16 volume and masks while its bones are separated.
    std::uint64_t second = 0;
    if (c.header && !c.options.text("second_pose").empty())
      second = static_cast<std::uint64_t>(c.header->geometry.voxel_count()) * 5;
    return MemoryEstimate{(256ull << 20) + second, 64ull << 20};
  };
  s.run = [](StageContext& c) {
    const auto t0 = clock_type::now();
    const LabelMap mask = c.options.boolean("pneumatic_cavities")
                              ? with_pneumatic_cavities(c.artifacts.get<Volume>("volume"), c.artifacts.get<LabelMap>("bone_mask"),
                                                        true, c.metrics["pneumatic_cavities"])
                              : c.artifacts.get<LabelMap>("bone_mask");
    std::optional<Plane> plane;
    if (c.artifacts.has("symmetry_plane")) plane = c.artifacts.get<Plane>("symmetry_plane");
    const double voxel = surface::distance_voxel_size_mm(mask.geometry);

    // Bones.
    const std::string landmarks = c.options.text("landmarks");
    const std::vector<rig::BoneSeed> seeds = read_seeds(landmarks);
    const rig::BoneSeparationResult sep =
        rig::separate_bones(mask, plane, seeds, separation_options(c.options), sub_progress(c.progress, 0.0, 0.4));
    c.run_dir.write_output("bones.json", sep.to_json().dump(2) + "\n");
    for (const auto& w : sep.warnings) c.warnings.push_back(w);
    const std::vector<NamedBoneMesh> bone_meshes = named_bone_meshes(sep);
    write_bone_outputs(c, sep, bone_meshes);

    // Geometric joint centres.
    rig::JointCentreOptions jo;
    jo.hinge_patch.contact_mm = c.options.number("contact_mm");
    jo.ball_patch.contact_mm = c.options.number("ball_contact_mm");
    jo.ball_patch.end_radius_mm = jo.hinge_patch.end_radius_mm = c.options.number("end_radius_mm");
    if (const std::string problem = jo.validate(); !problem.empty())
      throw ConfigError("rig.contact_mm / ball_contact_mm / end_radius_mm: " + problem);
    const auto tg = clock_type::now();
    const auto details = rig::geometric_joint_centre_details(sep, jo);
    const double geometric_ms = ms_since(tg);
    report_progress(c.progress, "geometric joint centres", 0.45);

    std::vector<JointResult> results;
    for (const auto& d : details) {
      JointResult r;
      r.joint = d.spec.joint;
      r.geometric = d.estimate;
      r.geometric.joint = d.spec.joint;
      if (r.geometric.method.empty()) r.geometric.method = d.fit.empty() ? "geometric" : d.fit;
      results.push_back(std::move(r));
    }

    // Second pose: functional estimates.
    const std::string second_file = c.options.text("second_pose");
    std::optional<SecondPose> pose;
    if (!second_file.empty()) {
      if (!std::filesystem::exists(second_file))
        throw InvalidInputError(fmt::format("rig.second_pose: {} does not exist", second_file));
      pose.emplace();
      pose->file = second_file;
      auto t = clock_type::now();
      io::ReadResult scan = io::read_volume(second_file, {}, sub_progress(c.progress, 0.45, 0.55));
      for (const auto& w : scan.warnings) c.warnings.push_back("second_pose: " + w);
      pose->seconds_read = ms_since(t) / 1e3;
      t = clock_type::now();
      MaskSettings ms;
      ms.threshold_hu = c.artifacts.get<Thresholds>("thresholds").tissue_bone_hu;
      ms.min_island_mm3 = c.options.number("second_pose_min_island_mm3");
      if (c.options.has("second_pose_thin_cortex_low_hu"))
        ms.thin_cortex_low_hu = c.options.number("second_pose_thin_cortex_low_hu");
      ms.artifact = "rig.second_pose bone mask";
      nlohmann::json cavities2;
      const LabelMap mask2 = with_pneumatic_cavities(scan.volume, compute_mask(scan.volume, ms, nullptr, pose->mask_metrics, {}),
                                                     c.options.boolean("pneumatic_cavities"), cavities2);
      pose->mask_metrics["pneumatic_cavities"] = cavities2;
      scan.volume = Volume{};
      pose->seconds_mask = ms_since(t) / 1e3;
      t = clock_type::now();

      // Two voxel grids cut a bone's surface into different staircases: a bone that matches fits to 0.3-0.6 of a
      // voxel, and to 0.9 where one scan's mask lost part of it (noise seed 2 of the sample phantom: humeri at 1.02
      // and 1.05 mm, 1 voxel = 1.217 mm); a wrong match the overlap and dislocation tests catch.
      const double max_rms = c.options.has("registration_max_rms_mm")
                                 ? c.options.number("registration_max_rms_mm")
                                 : std::max(voxel, surface::distance_voxel_size_mm(mask2.geometry));
      pose->registration_max_rms_mm = max_rms;
      const rig::RigidRegistrationOptions ro = rig::bone_registration_options(voxel, max_rms);
      const double floor_mm = c.options.number("registration_sd_floor_mm");

      // Each wing bone found in the second scan's whole bone surface, from starts about its joint's geometric
      // centre carried by its parent's motion (the bone's end nearest to the parent when the centre is not
      // identifiable).
      std::map<std::string, glm::dvec3> pivots;
      for (const JointResult& r : results)
        if (r.geometric.identifiable) pivots[r.joint] = r.geometric.centre;
      rig::PoseTrackingOptions to;
      to.registration = ro;
      const rig::PoseTrackingResult tracked =
          rig::track_bones(sep, mask2, pose->chain, pivots, rig::default_rigid_with_torso(), to);
      write_bone_segmentation(c, tracked.labels, sep, bone_meshes, "second_pose_bones.seg.nrrd");
      pose->labels = tracked.labels;
      for (const auto& [name, tb] : tracked.bones) {
        BoneMotion m;
        m.ok = tb.ok;
        m.reason = tb.ok ? "" : fmt::format("{} not found in the second pose ({}): {}", name, pose->file, tb.reason);
        m.registration = tb.registration;
        m.centroid = tb.centroid;
        pose->motions[name] = m;
        pose->tracking[name] = tb.to_json();
        pose->registration_ms_total += 1e3 * tb.seconds;
        pose->registration_ms_max = std::max(pose->registration_ms_max, tb.ok ? tb.registration.solve_ms : 0.0);
      }
      pose->seconds_track = ms_since(t) / 1e3;
      for (JointResult& r : results) {
        const rig::JointSpec& spec = details[&r - results.data()].spec;
        const FunctionalSpec fs = functional_spec(pose->chain, r.joint);
        nlohmann::json report = nlohmann::json::object();
        r.functional.joint = r.joint;
        r.functional.method = spec.kind == rig::JointKind::ball ? "score" : "sara";
        // Every link of the chain has its motion (found, or not with the reason).
        const BoneMotion* parent = fs.parent.empty() ? nullptr : &pose->motions.at(fs.parent);
        const BoneMotion* child = fs.child.empty() ? nullptr : &pose->motions.at(fs.child);
        if (!parent || !child || !parent->ok || !child->ok) {
          const std::string why = !parent || !child ? "its bones are not tracked between the scans"
                                  : !parent->ok     ? "parent bone: " + parent->reason
                                                    : "child bone: " + child->reason;
          r.functional.reason = fmt::format("{}: functional {} not possible: {}", r.joint, r.functional.method, why);
          r.functional_report = report;
          continue;
        }
        report["parent_bone"] = fs.parent;
        report["child_bone"] = fs.child;
        report["parent_registration"] = parent->registration.to_json();
        report["child_registration"] = child->registration.to_json();
        // Prior: the geometric centre (picks the point on a two-pose line), else the parent's end nearest
        // the child (the articular patch's joint location would need a patch).
        rig::FunctionalJointOptions fo;
        fo.joint = r.joint;
        glm::dvec3 prior = r.geometric.identifiable ? r.geometric.centre : 0.5 * (parent->centroid + child->centroid);
        fo.prior = prior;
        const double sd_p = std::max(pose_sd_at(*parent, prior), floor_mm);
        const double sd_c = std::max(pose_sd_at(*child, prior), floor_mm);
        fo.pose_sd_mm = std::sqrt(sd_p * sd_p + sd_c * sd_c);
        report["pose_sd_mm"] = fo.pose_sd_mm;
        report["prior"] = r.geometric.identifiable ? "geometric centre" : "midpoint of the two bones' centroids";
        const std::vector<rig::RigidTransform> pa = {rig::RigidTransform{}, parent->registration.transform};
        const std::vector<rig::RigidTransform> pb = {rig::RigidTransform{}, child->registration.transform};
        const auto tf = clock_type::now();
        try {
          if (spec.kind == rig::JointKind::ball) {
            const rig::ScoreResult sc = rig::score_centre(pa, pb, fo);
            r.fit_ms = ms_since(tf);
            r.functional = sc.estimate;
            if (sc.line_only) r.line_direction = sc.line_direction;
            report["score"] = sc.to_json();
          } else {
            const rig::SaraResult sa = rig::sara_axis(pa, pb, fo);
            r.fit_ms = ms_since(tf);
            if (sa.identifiable) {
              r.functional = sa.line_estimate();
              r.functional.identifiable = false;  // a line, not a point
              r.functional.reason = fmt::format("{}: SARA gives the hinge axis (a line); the point on it nearest the "
                                                "{} is reported",
                                                r.joint, report["prior"].get<std::string>());
              r.line_direction = sa.axis;
            } else {
              r.functional.identifiable = false;
              r.functional.reason = sa.reason;
              r.functional.covariance = glm::dmat3(rig::unidentified_variance_mm2);
            }
            report["sara"] = sa.to_json();
          }
          r.functional.joint = r.joint;
          r.functional.method = spec.kind == rig::JointKind::ball ? "score" : "sara";
          r.functional_ran = true;
        } catch (const Error& e) {
          r.fit_ms = ms_since(tf);
          r.functional.identifiable = false;
          r.functional.reason = fmt::format("{}: functional {} failed: {}", r.joint, r.functional.method, e.what());
        }
        if (r.line_direction)
          r.functional_sd_across_mm = sd_across(r.functional.covariance, *r.line_direction);
        else if (r.functional.identifiable)
          r.functional_sd_across_mm = r.functional.sd_mm();
        r.functional_report = report;
      }
    }
    report_progress(c.progress, "functional joint centres", 0.85);

    const double sd_floor = c.options.number("combine_sd_floor_mm");
    // Combination: inverse-covariance weighting of the geometric and the functional estimate (over the
    // directions each determines).
    for (JointResult& r : results) {
      if (!r.functional_ran) {
        r.combined = r.geometric;
        r.combination = {{"inputs", {"geometric"}}};
        continue;
      }
      rig::CombinedEstimate ce =
          rig::combine_estimates({with_sd_floor(r.geometric, sd_floor), with_sd_floor(r.functional, sd_floor)}, r.joint);
      std::vector<std::string> inputs = {"geometric", r.functional.method};
      // A hinge whose geometric fit found no condyles: the functional axis leaves the centre's place along
      // it open; the midpoint of the two bones' closest ends, projected on the axis, stands in with an sd
      // of hinge_prior_sd_mm along the axis (and nothing across it), so the joint gets a centre that says
      // how uncertain it is along the axis.
      const double prior_sd = c.options.number("hinge_prior_sd_mm");
      if (!ce.estimate.identifiable && r.line_direction && prior_sd > 0.0 && r.functional_report.contains("parent_bone") &&
          r.functional_report.contains("child_bone")) {
        auto ends = [&](const std::string& name) {
          std::vector<glm::dvec3> out;
          for (const auto& part : split_plus(name))
            if (const rig::SeparatedBone* b = sep.find(part))
              for (double sgn : {-0.5, 0.5}) out.push_back(b->centroid + sgn * b->length_mm * b->main_axis);
          return out;
        };
        const auto pe = ends(r.functional_report["parent_bone"].get<std::string>());
        const auto ce_ = ends(r.functional_report["child_bone"].get<std::string>());
        double best = 1e300;
        glm::dvec3 mid(0.0);
        for (const auto& a : pe)
          for (const auto& b : ce_)
            if (const double d = glm::length(a - b); d < best) best = d, mid = 0.5 * (a + b);
        if (best < 1e300) {
          const glm::dvec3 d = *r.line_direction;
          rig::CentreEstimate prior;
          prior.joint = r.joint;
          prior.method = "bone-end prior";
          prior.centre = mid;
          prior.covariance = prior_sd * prior_sd * glm::outerProduct(d, d) +
                             rig::unidentified_variance_mm2 * (glm::dmat3(1.0) - glm::outerProduct(d, d));
          prior.reason = "along the hinge axis only";
          const rig::CombinedEstimate with_prior = rig::combine_estimates(
              {with_sd_floor(r.geometric, sd_floor), with_sd_floor(r.functional, sd_floor), prior}, r.joint);
          if (with_prior.estimate.identifiable) {
            ce = with_prior;
            inputs.push_back("bone-end prior along the axis");
            r.functional_report["bone_end_prior"] = {{"point", vec_json(mid)}, {"sd_along_axis_mm", prior_sd}};
          }
        }
      }
      r.combined = ce.estimate;
      r.combined.method = inputs.size() > 2 ? "combined (functional axis, bone-end prior along it)" : "combined";
      if (!r.combined.identifiable && r.combined.reason.empty())
        r.combined.reason = "neither estimate determines every direction";
      if (!r.combined.identifiable && r.combined.reason.rfind(r.joint, 0) != 0)
        r.combined.reason = r.joint + ": " + r.combined.reason;
      r.combination = ce.to_json();
      r.combination["inputs"] = inputs;
      if (!ce.consistent)
        c.warnings.push_back(fmt::format("{}: geometric and functional estimates disagree (chi2 {:.1f} over {} dof)",
                                         r.joint, ce.chi2, ce.dof));
    }

    {
      std::vector<rig::CentreEstimate*> combined;
      for (JointResult& r : results) r.combined.joint = r.joint, combined.push_back(&r.combined);
      for (auto& w : rig::withdraw_implausible_wings(combined, sep.axes.body_length_mm)) c.warnings.push_back(std::move(w));
    }
    // The joints no articular fit reaches (neck, head, tail, digits, legs) and the end sites: placed by rules
    // from the bones (rule_joints.h), from the first scan alone.
    const std::size_t fitted_joints = results.size();
    const auto tr = clock_type::now();
    std::vector<rig::CentreEstimate> placed = rig::rule_joint_centres(sep);
    c.metrics["rule_joints_ms"] = ms_since(tr);
    for (rig::CentreEstimate& e : placed) {
      JointResult r;
      r.joint = e.joint;
      r.geometric = r.combined = std::move(e);
      r.combination = {{"inputs", {"rule"}}};
      results.push_back(std::move(r));
    }

    // joints.json.
    nlohmann::json joints = nlohmann::json::object();
    std::vector<io::MarkupPoint> points;
    std::map<std::string, glm::dvec3> centres;
    nlohmann::json fits = nlohmann::json::object();
    for (std::size_t i = 0; i < results.size(); ++i) {
      const JointResult& r = results[i];
      nlohmann::json j = estimate_json(r.combined, r.combined.method);
      j["kind"] = i < fitted_joints ? rig::to_string(details[i].spec.kind) : "rule";
      j["geometric"] = estimate_json(r.geometric, r.geometric.method);
      j["combined"] = estimate_json(r.combined, r.combined.method);  // the same as the top-level centre
      if (!pose || i >= fitted_joints) {
        j["functional"] = nullptr;
      } else {
        nlohmann::json f = estimate_json(r.functional, r.functional.method);
        if (r.line_direction) {
          f["determined"] = "line";
          f["line_point"] = vec_json(r.functional.centre);
          f["line_direction"] = vec_json(*r.line_direction);
          f["sd_across_mm"] = r.functional_sd_across_mm;
        } else {
          f["determined"] = r.functional.identifiable ? "point" : "nothing";
        }
        f["fit_ms"] = r.fit_ms;
        f["details"] = r.functional_report;
        j["functional"] = f;
      }
      j["combination"] = r.combination;
      if (r.combined.identifiable) {
        points.push_back({r.joint, r.combined.centre});
        centres[r.joint] = r.combined.centre;
      }
      joints[r.joint] = j;
      if (i < fitted_joints) fits[r.joint] = details[i].to_json();
    }
    std::map<std::string, rig::CentreEstimate> combined_of;
    for (const JointResult& r : results) combined_of[r.joint] = r.combined;
    const nlohmann::json bone_lengths = bone_lengths_json(combined_of);
    nlohmann::json doc = {{"format", "ivorybill.joints"},
                          {"version", 2},
                          {"units", "mm"},
                          {"frame", "LPS"},
                          {"midsagittal_plane", plane ? "symmetry_plane" : "estimated from the bone mask"},
                          {"landmarks", landmarks},
                          {"second_pose", second_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(second_file)},
                          {"joints", joints},
                          {"bone_lengths", bone_lengths},
                          {"fits", fits}};
    c.run_dir.write_output("joints.json", doc.dump(2) + "\n");
    if (!points.empty()) {
      io::write_mrk_json(c.run_dir.output_path("joints.mrk.json"), points, "joint_centres");
      c.run_dir.record_output("joints.mrk.json");
    } else {
      c.warnings.push_back("no joint centre is identifiable; joints.mrk.json not written");
    }

    // Rig: the root from the torso's centroid (no fit gives it).
    rig::SpecimenAxes axes{sep.axes.anterior, sep.axes.left, sep.axes.dorsal};
    rig::RigBuildOptions rbo;
    rbo.omit_missing = c.options.boolean("omit_missing_joints");
    std::vector<std::string> unidentified;
    for (const auto& r : results)
      if (!r.combined.identifiable) unidentified.push_back(r.joint);
    std::string root_source;
    for (const char* torso : {"sternum", "thoracic_spine"})
      if (const rig::SeparatedBone* b = sep.find(torso)) {
        centres["root"] = b->centroid;
        root_source = fmt::format("centroid of the {} piece", torso);
        break;
      }
    c.metrics["rig_root"] = root_source.empty() ? nlohmann::json(nullptr) : nlohmann::json(root_source);
    c.metrics["rig_built"] = false;
    const std::string mirror = c.options.text("mirror");
    const Plane mid = plane ? *plane : sep.axes.midsagittal;
    std::optional<rig::Rig> built;
    if (!centres.count("root")) {
      c.warnings.push_back("rig.json not written: neither the sternum nor the thoracic spine was found, so the rig has no root");
    } else if (centres.size() == 1) {
      c.warnings.push_back("rig.json not written: no joint centre is identifiable");
    } else {
      try {
        rig::Rig r = rig::build_rig(centres, axes, rbo);
        if (mirror == "left_from_right") r = rig::mirror_rig_side(r, mid, rig::Side::right);
        if (mirror == "right_from_left") r = rig::mirror_rig_side(r, mid, rig::Side::left);
        nlohmann::json rj = rig::rig_to_json(r);
        rj["root_source"] = root_source;
        rj["mirror"] = mirror;
        nlohmann::json omitted = nlohmann::json::object();
        for (std::size_t i = 0; i < results.size(); ++i)
          if (!results[i].combined.identifiable) omitted[results[i].joint] = results[i].combined.reason;
        rj["omitted_inputs"] = omitted;
        c.run_dir.write_output("rig.json", rj.dump(2) + "\n");
        c.metrics["rig_built"] = true;
        c.metrics["rig_joints"] = r.joints.size();
        c.metrics["rig_warnings"] = r.warnings.size();
        c.metrics["rig_mirror"] = mirror;
        built = std::move(r);
      } catch (const InvalidInputError& err) {
        c.warnings.push_back(fmt::format("rig.json not written: {} (unidentifiable joints: {})", err.what(),
                                         unidentified.empty() ? "none" : fmt::format("{}", fmt::join(unidentified, ", "))));
      }
    }

    // The joint centres in the second scan: each carried there by its parent bone's motion (the shoulder by the
    // torso's), as 3D Slicer markups to check on that scan.
    std::vector<io::MarkupPoint> second_points;
    std::vector<qa::JointGlyph> second_glyphs;  // the same, for report/rig_second_pose.png
    if (pose) {
      for (std::size_t i = 0; i < results.size(); ++i) {
        const JointResult& r = results[i];
        if (!r.combined.identifiable) continue;
        const FunctionalSpec fs = functional_spec(pose->chain, r.joint);
        if (fs.parent.empty()) continue;
        const BoneMotion& m = pose->motions.at(fs.parent);
        if (!m.ok) continue;
        second_points.push_back({r.joint, m.registration.transform.apply(r.combined.centre)});
        second_glyphs.push_back({r.joint, second_points.back().position, r.combined.sd_mm(), {0.85, 0.1, 0.1}});
      }
      if (!second_points.empty()) {
        io::write_mrk_json(c.run_dir.output_path("second_pose_joints.mrk.json"), second_points, "joint_centres_second_pose");
        c.run_dir.record_output("second_pose_joints.mrk.json");
      }
    }

    // QA picture: bones coloured per bone, joint centres as spheres of radius sd, dorsal view.
    nlohmann::json images = nlohmann::json::array();
    if (c.options.boolean("picture")) {
      const auto tp = clock_type::now();
      // One picture of the report: the bones in their colours and the joints' glyphs, or a warning saying why not.
      auto render = [&](const std::vector<NamedBoneMesh>& bones, const std::vector<qa::JointGlyph>& glyphs,
                        const qa::JointRenderOptions& options, const std::string& file, const std::string& caption) {
        std::vector<qa::MeshLayer> layers;
        for (const NamedBoneMesh& b : bones) layers.push_back({&b.mesh, b.colour, 1.0, b.name});
        try {
          qa::render_joints_png(layers, glyphs, options, c.run_dir.output_path("report/" + file));
          c.run_dir.record_output("report/" + file);
          images.push_back({{"file", file}, {"caption", caption}});
        } catch (const qa::DisplayUnavailableError& e) {
          c.warnings.push_back(file + " not rendered: " + e.what());
        } catch (const qa::NothingToRenderError& e) {
          c.warnings.push_back(file + " not rendered: " + e.what());
        }
      };
      // Fitted joints red, joints placed by rules orange.
      std::vector<qa::JointGlyph> glyphs;
      int fitted_shown = 0, placed_shown = 0;
      for (std::size_t i = 0; i < results.size(); ++i) {
        const JointResult& r = results[i];
        if (!r.combined.identifiable) continue;
        const bool fitted = i < fitted_joints;
        (fitted ? fitted_shown : placed_shown)++;
        glyphs.push_back({r.joint, r.combined.centre, r.combined.sd_mm(), fitted ? glm::dvec3(0.85, 0.1, 0.1) : glm::dvec3(0.95, 0.6, 0.1)});
      }
      if (centres.count("root")) glyphs.push_back({"root", centres.at("root"), 2.0, {0.2, 0.2, 0.2}});
      qa::JointRenderOptions jr;
      jr.render.view = qa::View::dorsal;
      jr.render.anterior = sep.axes.anterior, jr.render.left = sep.axes.left, jr.render.dorsal = sep.axes.dorsal;
      jr.render.title = "dorsal view: separated bones and joint centres";
      jr.render.margin = 0.12;  // the topmost joint's label clears the title and legend lines (0.08 put it on them)
      jr.legend = fmt::format("{} bones ({} named, unnamed grey); spheres of radius sd: {} fitted joint centres (red), {} placed "
                              "by rules (orange)",
                              bone_meshes.size(), sep.named_count(), fitted_shown, placed_shown);
      const std::string caption = fmt::format(
          "dorsal view: bones coloured per bone, {} fitted joint centres ({}, red) and {} placed by rules (neck, tail, "
          "digits, legs, end sites; orange) as spheres of radius sd (clamped to 1.5-6 mm)",
          fitted_shown, pose ? "geometric and functional combined" : "geometric", placed_shown);
      render(bone_meshes, glyphs, jr, "rig_joints.png", caption);
      // The second scan: its bones as pose tracking found them, each joint centre carried there by its parent
      // bone's motion — where a wrong match would show at once.
      if (pose && !pose->labels.voxels.empty()) {
        const std::vector<NamedBoneMesh> second = tracked_bone_meshes(pose->labels, bone_meshes);
        qa::JointRenderOptions jr2 = jr;
        jr2.render.title = "second pose: bones found by registration";
        jr2.legend = fmt::format("{} bones found in {}; red spheres: {} joint centres carried by their parent bone",
                                 second.size(), std::filesystem::path(pose->file).filename().string(),
                                 second_glyphs.size());
        render(second, second_glyphs, jr2, "rig_second_pose.png",
               "second pose (dorsal view): each bone of the first scan where pose tracking found it in the second, "
               "joint centres carried by their parent bone's motion");
      }
      c.metrics["picture_seconds"] = ms_since(tp) / 1e3;
    }
    c.metrics["images"] = images;

    // Metrics.
    c.metrics["second_pose"] = second_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(second_file);
    if (!pose) {
      c.metrics["functional_fits"] = "not run: one scan only (rig.second_pose empty); geometric fits only";
    } else {
      int lines = 0, failed = 0;
      double fit_max = 0.0;
      for (const auto& r : results) {
        lines += r.line_direction.has_value();
        failed += !r.functional_ran;
        fit_max = std::max(fit_max, r.fit_ms);
      }
      nlohmann::json registrations = nlohmann::json::object();
      for (const auto& [bone, m] : pose->motions)
        registrations[bone] = m.ok ? nlohmann::json{{"rms_mm", m.registration.rms_mm},
                                                    {"rotation_deg", m.registration.rotation_deg},
                                                    {"iterations", m.registration.iterations},
                                                    {"solve_ms", m.registration.solve_ms}}
                                   : nlohmann::json{{"failed", m.reason}};
      c.metrics["functional_fits"] = {{"poses", 2},
                                      {"joints_with_line", lines},
                                      {"joints_not_run", failed},
                                      {"max_fit_ms", fit_max},
                                      {"registration_ms_total", pose->registration_ms_total},
                                      {"registration_ms_max", pose->registration_ms_max},
                                      {"registration_max_rms_mm", pose->registration_max_rms_mm},
                                      {"registrations", registrations},
                                      {"tracking", pose->tracking},
                                      {"second_pose_mask", pose->mask_metrics},
                                      {"seconds_read", pose->seconds_read},
                                      {"seconds_mask", pose->seconds_mask},
                                      {"seconds_track", pose->seconds_track}};
    }
    c.metrics["geometric_ms"] = geometric_ms;
    c.metrics["bones_found"] = sep.bones.size();
    c.metrics["bones_named"] = sep.named_count();
    c.metrics["bones_missing"] = sep.missing;
    c.metrics["connected_pieces"] = sep.connected_pieces;
    c.metrics["landmarks"] = seeds.size();
    c.metrics["joints_total"] = results.size();
    c.metrics["joints_identifiable"] = centres.size() - centres.count("root");
    c.metrics["joints_unidentifiable"] = unidentified;
    c.metrics["midsagittal_plane"] = plane ? "symmetry_plane" : "estimated";
    c.metrics["truth"] = nullptr;
    if (!c.truth.empty()) {
      const auto truth = truth_joints(nlohmann::json::parse(read_file(c.truth)));
      nlohmann::json errors = nlohmann::json::object();
      double sum = 0.0, worst = 0.0;
      int n = 0;
      auto entry = [&](const rig::CentreEstimate& e, const glm::dvec3& t) {
        const double err = glm::length(e.centre - t);
        const double sd = e.sd_mm();
        return nlohmann::json{{"error_mm", err},
                              {"error_voxels", err / voxel},
                              {"sd_mm", sd},
                              {"error_over_sd", sd > 0.0 ? nlohmann::json(err / sd) : nlohmann::json(nullptr)}};
      };
      for (const auto& r : results) {
        const auto it = truth.find(r.joint);
        if (it == truth.end()) continue;
        nlohmann::json j = nlohmann::json::object();
        if (r.combined.identifiable) {
          j = entry(r.combined, it->second);  // the reported centre
          sum += j["error_mm"].get<double>(), worst = std::max(worst, j["error_mm"].get<double>()), ++n;
        }
        if (r.geometric.identifiable) j["geometric"] = entry(r.geometric, it->second);
        if (pose && r.functional_ran) {
          nlohmann::json f;
          f["point_error_mm"] = glm::length(r.functional.centre - it->second);
          if (r.line_direction) {
            const glm::dvec3 q = it->second - r.functional.centre;
            const double across = glm::length(q - glm::dot(q, *r.line_direction) * *r.line_direction);
            f["line_distance_mm"] = across;
            f["line_distance_voxels"] = across / voxel;
            f["sd_across_mm"] = r.functional_sd_across_mm;
            f["line_distance_over_sd"] =
                r.functional_sd_across_mm > 0 ? nlohmann::json(across / r.functional_sd_across_mm) : nlohmann::json(nullptr);
          }
          j["functional"] = f;
        }
        if (r.combined.identifiable && pose) j["combined"] = entry(r.combined, it->second);
        if (!j.empty()) errors[r.joint] = j;
      }
      if (centres.count("root") && truth.count("root"))
        c.metrics["root_offset_mm"] = glm::length(centres.at("root") - truth.at("root"));
      // Bone lengths against the truth's joint-to-joint distances.
      nlohmann::json lengths = nlohmann::json::object();
      for (const BoneSpan& b : bone_spans()) {
        if (!bone_lengths.contains(b.bone) || !truth.count(b.from) || !truth.count(b.to)) continue;
        const double t = glm::length(truth.at(b.to) - truth.at(b.from));
        const double l = bone_lengths[b.bone]["length_mm"].get<double>();
        lengths[b.bone] = {{"length_mm", l}, {"truth_mm", t}, {"error_percent", 100.0 * (l - t) / t}};
      }
      c.metrics["truth"] = {{"file", c.truth.string()},
                            {"voxel_size_mm", voxel},
                            {"joints", errors},
                            {"bone_lengths", lengths},
                            {"compared", n},
                            {"mean_error_mm", n ? nlohmann::json(sum / n) : nlohmann::json(nullptr)},
                            {"max_error_mm", n ? nlohmann::json(worst) : nlohmann::json(nullptr)}};
    }
    c.metrics["seconds"] = std::chrono::duration<double>(clock_type::now() - t0).count();
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
