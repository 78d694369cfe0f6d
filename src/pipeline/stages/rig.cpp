// Stage `rig`: the bone mask split into named bones (rig/bone_separation.h), every joint of the rig estimated
// from them (rig/joint_estimation.h: geometric fits of the wing joints; with a second scan in another pose the
// functional estimates combined with them; the other joints placed by rules) and the skeleton rig
// (rig/rig_model.h). This file holds the stage's I/O, pictures and metrics; the numerics live in src/rig.
// Outputs: bones.json (the separation: names, volumes, missing bones), bones.seg.nrrd (its label map as a 3D
// Slicer segmentation), bones/<name>.vtp (each named bone's surface), second_pose_bones.seg.nrrd (the second
// scan's voxels each found bone explains), report/rig_second_pose.png (them, drawn), second_pose_joints.mrk.json
// (the joint centres carried into the second scan by their parent bones), joints.json (every joint with its
// geometric, functional and combined estimates; "centre" is the combined one; an unidentifiable estimate has
// centre null and its reason, never a number), joints.mrk.json (the identifiable centres as 3D Slicer markups),
// rig.json when the rig can be built, and report/rig_joints.png (bones coloured per bone, joint centres as
// spheres of radius sd, dorsal view).
// Uses the "symmetry_plane" artifact as the midsagittal plane when a symmetry stage ran before.
// Units: mm, LPS (the first scan's frame).
#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/plane.h"
#include "io/nrrd.h"
#include "io/slicer_markups.h"
#include "io/volume_reader.h"
#include "pipeline/stages/bone_outputs.h"
#include "pipeline/stages/masks.h"
#include "pipeline/stages/rig_input.h"
#include "pipeline/stages/stages.h"
#include "qa/headless_display.h"
#include "qa/joint_render.h"
#include "rig/bone_separation.h"
#include "rig/joint_estimation.h"
#include "rig/joint_truth_errors.h"
#include "rig/naming_truth_errors.h"
#include "rig/pneumatic_cavities.h"
#include "rig/rig_model.h"
#include "surface/surface_distance.h"
#include "volume/bone_cavity_fill.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/thin_cortex_bone_mask.h"

namespace ivorybill::pipeline::stages {
namespace {

using clock_type = std::chrono::steady_clock;
double ms_since(clock_type::time_point t) {
  return std::chrono::duration<double, std::milli>(clock_type::now() - t).count();
}

std::vector<rig::BoneSeed> read_seeds(const std::string& file) {
  std::vector<rig::BoneSeed> seeds;
  if (!file.empty())
    for (const auto& p : io::read_slicer_markups(file)) seeds.push_back({p.label, p.position});
  return seeds;
}

Volume over_mask(const Volume& hu, const LabelMap& mask) {
  return hu.geometry.same_grid(mask.geometry) ? hu : volume::crop(hu, volume::box_in(hu.geometry, mask.geometry));
}

// The bone mask with its pneumatic cavities filled (rig/pneumatic_cavities.h), over the mask's own (cropped) grid.
LabelMap with_pneumatic_cavities(const Volume& hu, const LabelMap& mask, nlohmann::json& metrics) {
  rig::PneumaticCavityResult r = rig::fill_pneumatic_cavities(over_mask(hu, mask), mask);
  metrics = r.to_json();
  return std::move(r.mask);
}

// The bone that separation and the fits work on: the mask without its faint voxels beside core bone
// (volume::CoreHalo::any_core), its islands below min_island_mm3 dropped and cropped again, as the bone mask was
// made before it kept a thin cortex's faint voxels. Those voxels are the wall of a thin cortex; but where two bones
// meet closer than a voxel they are what joins them, and without them the joint shows as a gap.
LabelMap without_faint_joins(const Volume& hu, double core_hu, double min_island_mm3, LabelMap mask) {
  volume::drop_faint_beside_core(over_mask(hu, mask), core_hu, volume::CoreHalo::any_core, mask);
  volume::remove_small_components(mask, min_island_mm3);
  const std::optional<volume::IndexBox> box = volume::nonzero_bounds(mask, 2);
  if (!box) throw InvalidInputError("rig: the bone mask holds no bone above the bone threshold");
  LabelMap cropped = volume::crop(mask, *box);
  // On the volume's grid exactly (as masks.cpp places the bone mask): its origin from the volume's own.
  const volume::IndexBox in_volume = volume::box_in(hu.geometry, cropped.geometry);
  cropped.geometry.origin =
      hu.geometry.index_to_physical(glm::dvec3(in_volume.lo[0], in_volume.lo[1], in_volume.lo[2]));
  return cropped;
}

// `solid`: the options for the solid bone (solid_* in place of the thresholded bone's).
rig::BoneSeparationOptions separation_options(const ResolvedOptions& o, bool solid) {
  const std::string prefix = solid ? "solid_" : "";
  rig::BoneSeparationOptions s;
  s.max_hole_mm3 = o.number("max_hole_mm3");
  s.thickness_jump_ratio = o.number(prefix + "thickness_jump_ratio");
  s.min_split_depth_voxels = o.number("min_split_depth_voxels");
  s.bend_turn_deg = o.number(prefix + "bend_turn_deg");
  return s;
}

// The thresholded bone: bone_mask's material (its filled interiors and pneumatic walls left out), without the
// faint voxels that join bones, its pneumatic cavities filled. Separation and the fits were first tuned on it.
LabelMap thresholded_bone(StageContext& c) {
  LabelMap mask = c.artifacts.get<LabelMap>("bone_mask");
  for (std::uint8_t& v : mask.voxels) v = v == volume::kBoneMaterial ? 1 : 0;
  if (c.artifacts.has("volume") && c.artifacts.has("thresholds"))  // (a mask given as it is has no scan)
    mask =
        without_faint_joins(c.artifacts.get<Volume>("volume"), c.artifacts.get<Thresholds>("thresholds").tissue_bone_hu,
                            c.options.number("min_island_mm3"), std::move(mask));
  if (!c.options.boolean("pneumatic_cavities")) return mask;
  return with_pneumatic_cavities(c.artifacts.get<Volume>("volume"), mask, c.metrics["pneumatic_cavities"]);
}

// The solid bone: bone_mask as it is, every cortex whole and the cavities and marrow inside filled (with
// bone_mask.solid). A cortex thinner than a voxel stays in one piece here; where bones meet closer than a voxel
// they are joined, and only the bends and constrictions part them.
LabelMap solid_bone(StageContext& c) {
  LabelMap mask = c.artifacts.get<LabelMap>("bone_mask");
  for (std::uint8_t& v : mask.voxels) v = v != 0;
  return mask;
}

// How well a separation went: the wings' and girdles' bones that have a name (what the wing joints' fits need,
// rig/joint_centres.h), then all named bones.
std::pair<int, int> named_bones(const rig::BoneSeparationResult& sep) {
  int wing = 0;
  for (const rig::SeparatedBone& b : sep.bones)
    for (const char* side : {"l_", "r_"})
      for (const char* bone : {"coracoid", "scapula", "humerus", "radius", "ulna", "radioulna", "carpometacarpus"})
        wing += b.name == std::string(side) + bone;
  return {wing, sep.named_count()};
}

struct SeparatedBoneMask {
  LabelMap mask;
  rig::BoneSeparationResult separation;
};

// The bone separated as rig.separation_mask says. `auto` separates both the thresholded and the solid bone and keeps
// the one whose wings have more named bones, then more named bones in all, the solid one on a tie (it holds each bone
// whole): the naming names a piece only when its size and place fit the bone, so more names are more bones separated
// whole. The thresholded bone keeps joints that show as faint gaps and loses a thin cortex around marrow; the solid
// bone keeps the cortex and joins the bones at such joints. Over the phantom family
// (tests/bench/phantom_family_eval.py) auto chose the solid bone on most variants; on the bundled sample the
// thresholded (12 named wing bones against 8). The counts go into the metrics.
SeparatedBoneMask separated_bone(StageContext& c, const std::optional<Plane>& plane,
                                 const std::vector<rig::BoneSeed>& seeds) {
  const std::string mode = c.options.text("separation_mask");
  nlohmann::json& m = c.metrics["separation_mask"];
  m = {{"option", mode}};
  std::optional<SeparatedBoneMask> chosen;
  std::pair<int, int> chosen_named;
  const double share = mode == "auto" ? 0.2 : 0.4;
  double at = 0.0;
  for (const bool solid : {false, true}) {
    if (mode != "auto" && (mode == "solid") != solid) continue;
    SeparatedBoneMask candidate;
    candidate.mask = solid ? solid_bone(c) : thresholded_bone(c);
    candidate.separation = rig::separate_bones(candidate.mask, plane, seeds, separation_options(c.options, solid),
                                               sub_progress(c.progress, at, at + share));
    at += share;
    const auto named = named_bones(candidate.separation);
    m["wing_bones_named"][solid ? "solid" : "thresholded"] = named.first;
    m["bones_named"][solid ? "solid" : "thresholded"] = named.second;
    if (!chosen || named >= chosen_named) {
      chosen = std::move(candidate);
      chosen_named = named;
      m["chosen"] = solid ? "solid" : "thresholded";
    }
  }
  return std::move(*chosen);
}

rig::JointEstimationOptions estimation_options(const ResolvedOptions& o) {
  rig::JointEstimationOptions e;
  e.geometric.hinge_patch.contact_mm = o.number("contact_mm");
  e.geometric.ball_patch.contact_mm = o.number("ball_contact_mm");
  e.geometric.ball_patch.end_radius_mm = e.geometric.hinge_patch.end_radius_mm = o.number("end_radius_mm");
  e.geometric.ball_end_cap_fraction = o.number("ball_end_cap_fraction");
  e.geometric.ball_cap_min_half_angle_deg = o.number("ball_cap_min_half_angle_deg");
  if (o.has("registration_max_rms_mm")) e.registration_max_rms_mm = o.number("registration_max_rms_mm");
  e.registration_sd_floor_mm = o.number("registration_sd_floor_mm");
  e.combine_sd_floor_mm = o.number("combine_sd_floor_mm");
  e.hinge_prior_sd_mm = o.number("hinge_prior_sd_mm");
  return e;
}

// The second scan's bone mask, made as the bone_mask stage makes it (masks.h, the threshold of "thresholds"; the
// mask options are this stage's second_pose_* options, which must be set as bone_mask's). The second scan is not
// separated into bones: its opened joints leave no gaps at 1 mm voxels; pose tracking finds each bone in it.
struct SecondPoseMask {
  LabelMap mask;
  nlohmann::json metrics = nlohmann::json::object();
  double seconds_read = 0.0, seconds_mask = 0.0;
};
SecondPoseMask read_second_pose_mask(StageContext& c, const std::string& file) {
  if (!std::filesystem::exists(file)) throw InvalidInputError(fmt::format("rig.second_pose: {} does not exist", file));
  SecondPoseMask out;
  auto t = clock_type::now();
  io::ReadResult scan = io::read_volume(file, {}, sub_progress(c.progress, 0.4, 0.5));
  for (const auto& w : scan.warnings) c.warnings.push_back("second_pose: " + w);
  out.seconds_read = ms_since(t) / 1e3;
  t = clock_type::now();
  MaskSettings ms;
  ms.threshold_hu = c.artifacts.get<Thresholds>("thresholds").tissue_bone_hu;
  ms.min_island_mm3 = c.options.number("second_pose_min_island_mm3");
  if (c.options.has("second_pose_thin_cortex_low_hu"))
    ms.thin_cortex_low_hu = c.options.number("second_pose_thin_cortex_low_hu");
  ms.artifact = "rig.second_pose bone mask";
  out.mask = without_faint_joins(scan.volume, ms.threshold_hu, ms.min_island_mm3,
                                 compute_mask(scan.volume, ms, nullptr, out.metrics, {}));
  nlohmann::json cavities;
  if (c.options.boolean("pneumatic_cavities")) out.mask = with_pneumatic_cavities(scan.volume, out.mask, cavities);
  out.metrics["pneumatic_cavities"] = cavities;
  out.seconds_mask = ms_since(t) / 1e3;
  return out;
}

// joints.json (every joint with its geometric, functional and combined estimates; "centre" is the combined one),
// joints.mrk.json (the identifiable centres) and second_pose_joints.mrk.json (them carried into the second scan by
// their parent bones, to check on that scan in 3D Slicer).
void write_joint_outputs(StageContext& c, const rig::JointEstimation& est, const std::string& landmarks,
                         const std::string& second_file, bool plane_given) {
  nlohmann::json doc = {{"format", "ivorybill.joints"},
                        {"version", 2},
                        {"units", "mm"},
                        {"frame", "LPS"},
                        {"midsagittal_plane", plane_given ? "symmetry_plane" : "estimated from the bone mask"},
                        {"landmarks", landmarks},
                        {"second_pose", second_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(second_file)}};
  doc.update(est.to_json());
  c.run_dir.write_output("joints.json", doc.dump(2) + "\n");
  auto write_markups = [&](const std::map<std::string, glm::dvec3>& centres, const std::string& file,
                           const std::string& list) {
    std::vector<io::MarkupPoint> points;
    for (const rig::JointRecord& r : est.joints)  // in the rig's order
      if (const auto it = centres.find(r.joint); it != centres.end()) points.push_back({r.joint, it->second});
    if (points.empty()) return false;
    io::write_mrk_json(c.run_dir.output_path(file), points, list);
    c.run_dir.record_output(file);
    return true;
  };
  if (!write_markups(est.centres(), "joints.mrk.json", "joint_centres"))
    c.warnings.push_back("no joint centre is identifiable; joints.mrk.json not written");
  write_markups(est.second_pose_centres(), "second_pose_joints.mrk.json", "joint_centres_second_pose");
}

// rig.json: the hierarchy with frames and limits from the identifiable centres and the root, one side optionally
// replaced by the mirror of the other; a warning saying why when it cannot be built.
void write_rig(StageContext& c, const rig::JointEstimation& est, const rig::BoneSeparationResult& sep,
               const std::optional<Plane>& plane) {
  c.metrics["rig_root"] = est.root ? nlohmann::json(est.root_source) : nlohmann::json(nullptr);
  c.metrics["rig_built"] = false;
  if (!est.root) {
    c.warnings.push_back(
        "rig.json not written: neither the sternum nor the thoracic spine was found, so the rig has no root");
    return;
  }
  if (est.centres().empty()) {
    c.warnings.push_back("rig.json not written: no joint centre is identifiable");
    return;
  }
  const std::string mirror = c.options.text("mirror");
  rig::RigBuildOptions rbo;
  rbo.omit_missing = c.options.boolean("omit_missing_joints");
  try {
    rig::Rig r = rig::build_rig(est.rig_centres(), {sep.axes.anterior, sep.axes.left, sep.axes.dorsal}, rbo);
    const Plane mid = plane ? *plane : sep.axes.midsagittal;
    if (mirror == "left_from_right") r = rig::mirror_rig_side(r, mid, rig::Side::right);
    if (mirror == "right_from_left") r = rig::mirror_rig_side(r, mid, rig::Side::left);
    nlohmann::json rj = rig::rig_to_json(r);
    rj["root_source"] = est.root_source;
    rj["mirror"] = mirror;
    nlohmann::json omitted = nlohmann::json::object();
    for (const rig::JointRecord& j : est.joints)
      if (!j.combined.identifiable) omitted[j.joint] = j.combined.reason;
    rj["omitted_inputs"] = omitted;
    c.run_dir.write_output("rig.json", rj.dump(2) + "\n");
    c.artifacts.put("rig", r);
    c.metrics["rig_built"] = true;
    c.metrics["rig_joints"] = r.joints.size();
    c.metrics["rig_warnings"] = r.warnings.size();
    c.metrics["rig_mirror"] = mirror;
  } catch (const InvalidInputError& err) {
    const std::vector<std::string> missing = est.unidentifiable();
    c.warnings.push_back(fmt::format("rig.json not written: {} (unidentifiable joints: {})", err.what(),
                                     missing.empty() ? "none" : fmt::format("{}", fmt::join(missing, ", "))));
  }
}

// report/rig_joints.png (dorsal view: bones coloured per bone, fitted joint centres red and those placed by rules
// orange, as spheres of radius sd) and, with a second pose, report/rig_second_pose.png (the second scan's bones as
// pose tracking found them, each joint centre carried there by its parent bone: where a wrong match shows at once).
void render_pictures(StageContext& c, const rig::JointEstimation& est, const rig::BoneSeparationResult& sep,
                     const std::vector<NamedBoneMesh>& bone_meshes, const std::string& second_file) {
  const auto t0 = clock_type::now();
  nlohmann::json images = nlohmann::json::array();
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
  const glm::dvec3 red(0.85, 0.1, 0.1), orange(0.95, 0.6, 0.1);
  std::vector<qa::JointGlyph> glyphs;
  int fitted = 0, placed = 0;
  for (const rig::JointRecord& r : est.joints) {
    if (!r.combined.identifiable) continue;
    const bool fit = r.origin == rig::JointOrigin::fitted;
    (fit ? fitted : placed)++;
    glyphs.push_back({r.joint, r.combined.centre, r.combined.sd_mm(), fit ? red : orange});
  }
  if (est.root) glyphs.push_back({"root", *est.root, 2.0, {0.2, 0.2, 0.2}});
  qa::JointRenderOptions jr;
  jr.render.view = qa::View::dorsal;
  jr.render.anterior = sep.axes.anterior, jr.render.left = sep.axes.left, jr.render.dorsal = sep.axes.dorsal;
  jr.render.title = "dorsal view: separated bones and joint centres";
  jr.render.margin = 0.12;  // room for the topmost joint's label below the title and legend lines
  jr.legend = fmt::format(
      "{} bones ({} named, unnamed grey); spheres of radius sd: {} fitted joint centres (red), {} placed "
      "by rules (orange)",
      bone_meshes.size(), sep.named_count(), fitted, placed);
  render(bone_meshes, glyphs, jr, "rig_joints.png",
         fmt::format("dorsal view: bones coloured per bone, {} fitted joint centres ({}, red) and {} placed by rules "
                     "(neck, tail, digits, legs, end sites; orange) as spheres of radius sd (clamped to 1.5-6 mm)",
                     fitted, est.second_pose ? "geometric and functional combined" : "geometric", placed));
  if (est.second_pose && !est.second_pose->tracking.labels.voxels.empty()) {
    std::vector<qa::JointGlyph> carried;
    for (const auto& [joint, p] : est.second_pose_centres())
      carried.push_back({joint, p, est.find(joint)->combined.sd_mm(), red});
    const std::vector<NamedBoneMesh> second = tracked_bone_meshes(est.second_pose->tracking.labels, bone_meshes);
    qa::JointRenderOptions jr2 = jr;
    jr2.render.title = "second pose: bones found by registration";
    jr2.legend = fmt::format("{} bones found in {}; red spheres: {} joint centres carried by their parent bone",
                             second.size(), std::filesystem::path(second_file).filename().string(), carried.size());
    render(second, carried, jr2, "rig_second_pose.png",
           "second pose (dorsal view): each bone of the first scan where pose tracking found it in the second, "
           "joint centres carried by their parent bone's motion");
  }
  c.metrics["images"] = images;
  c.metrics["picture_seconds"] = ms_since(t0) / 1e3;
}

// The functional fits' summary: lines found, fits not run, timings, and each bone's registration and tracking.
nlohmann::json functional_metrics(const rig::JointEstimation& est, const SecondPoseMask& second) {
  const rig::SecondPoseTracking& pose = *est.second_pose;
  int lines = 0, not_run = 0;
  double fit_max = 0.0;
  for (const rig::JointRecord& r : est.joints)
    if (r.functional) {
      lines += r.functional->line_direction.has_value();
      not_run += !r.functional->ran;
      fit_max = std::max(fit_max, r.functional->fit_ms);
    }
  nlohmann::json registrations = nlohmann::json::object(), tracking = nlohmann::json::object();
  double total_ms = 0.0, max_ms = 0.0;
  for (const auto& [link, tb] : pose.tracking.bones) {
    registrations[link] = tb.ok ? nlohmann::json{{"rms_mm", tb.registration.rms_mm},
                                                 {"rotation_deg", tb.registration.rotation_deg},
                                                 {"iterations", tb.registration.iterations},
                                                 {"solve_ms", tb.registration.solve_ms}}
                                : nlohmann::json{{"failed", pose.problem(link)}};
    tracking[link] = tb.to_json();
    total_ms += 1e3 * tb.seconds;
    if (tb.ok) max_ms = std::max(max_ms, tb.registration.solve_ms);
  }
  return {{"poses", 2},
          {"joints_with_line", lines},
          {"joints_not_run", not_run},
          {"max_fit_ms", fit_max},
          {"registration_ms_total", total_ms},
          {"registration_ms_max", max_ms},
          {"registration_max_rms_mm", pose.registration_max_rms_mm},
          {"registrations", registrations},
          {"tracking", tracking},
          {"second_pose_mask", second.metrics},
          {"seconds_read", second.seconds_read},
          {"seconds_mask", second.seconds_mask},
          {"seconds_track", pose.seconds}};
}

}  // namespace

StageDefinition rig_stage() {
  StageDefinition s;
  s.name = "rig";
  s.version = 19;  // part of the stage's hash: raised when the results change for the same options
  s.summary =
      "bones separated and named, geometric (and with a second pose functional and combined) joint centres "
      "of the wings, the other joints placed by rules, skeleton rig -> bones.json, joints.json, joints.mrk.json, "
      "rig.json, report/rig_joints.png";
  s.consumes = {"bone_mask", "thresholds", "volume"};
  s.optional_consumes = {"symmetry_plane"};  // the midsagittal plane when a symmetry stage ran
  // "rig" only when the rig can be built; "second_pose" only with one (the patagium's load)
  s.produces = {"rig", "bone_meshes", "second_pose"};
  const rig::BoneSeparationOptions sep;
  const rig::JointEstimationOptions est;
  s.options = {
      input_path_option("landmarks",
                        "3D Slicer markups (.mrk.json or .fcsv), one point inside each bone named as the "
                        "bone (l_humerus, ...); empty: bones named automatically"),
      input_path_option("second_pose",
                        "a scan of the specimen in another pose (same formats as the input): each wing bone is "
                        "registered between the poses and SCoRE/SARA estimates are combined with the geometric "
                        "ones; empty: geometric fits only"),
      number_option("min_island_mm3", MaskSettings{}.min_island_mm3, 0, 1e9, "mm3",
                    "pieces of the bone the rig separates (the bone mask without the faint voxels that join bones) "
                    "below this are specks: as bone_mask.min_island_mm3 (set it the same)"),
      number_option("second_pose_min_island_mm3", MaskSettings{}.min_island_mm3, 0, 1e9, "mm3",
                    "the second pose's bone mask: as bone_mask.min_island_mm3 (set it the same)"),
      optional_number_option("second_pose_thin_cortex_low_hu", -1024, 3071, "HU",
                             "the second pose's bone mask: as bone_mask.thin_cortex_low_hu (set it the same)"),
      optional_number_option("registration_max_rms_mm", 0.01, 20.0, "mm",
                             "a bone registration whose final RMS point-to-plane distance exceeds this has failed; "
                             "empty: one voxel of the coarser scan (the geometric mean of its spacings)"),
      number_option("registration_sd_floor_mm", est.registration_sd_floor_mm, 0.0, 10.0, "mm",
                    "smallest sd of a registered bone's position at the joint (the voxel quantisation of both "
                    "scans' masks, which the registration's own covariance does not see)"),
      number_option("combine_sd_floor_mm", est.combine_sd_floor_mm, 0.0, 10.0, "mm",
                    "in the combination, no determined direction of an estimate has an sd below this (half a "
                    "voxel of the sample scan: fits to voxel-face points are not more certain than the grid)"),
      number_option("hinge_prior_sd_mm", est.hinge_prior_sd_mm, 0.0, 50.0, "mm",
                    "a hinge whose geometric fit found no condyles: its centre along the functional axis from the "
                    "midpoint of the bones' closest ends, with this sd (about the half-width of a condyle pair; "
                    "0: no centre for such a hinge)"),
      choice_option(
          "separation_mask", "auto", {"auto", "thresholded", "solid"},
          "the bone that is separated into bones: thresholded (bone_mask's material without the faint "
          "voxels that join bones, pneumatic cavities filled: joints narrower than a voxel show as gaps, "
          "a cortex thinner than a voxel falls apart), solid (bone_mask as it is: whole cortices, cavities "
          "filled, bones that touch joined), or auto: both, keeping the one whose wings have more named bones"),
      number_option("solid_thickness_jump_ratio", 0.0, 0.0, 0.99, "",
                    "as thickness_jump_ratio, on the solid bone (0: its whole flat bones, the sternum's plate and "
                    "keel, would fall into fragments at the jump)"),
      number_option("solid_bend_turn_deg", 70.0, 0.0, 180.0, "deg",
                    "as bend_turn_deg, on the solid bone, whose limbs are whole chains where bones touch"),
      boolean_option("pneumatic_cavities", true,
                     "fill enclosed air walled brighter than flesh and tied to bone into the bone mask (a pneumatized "
                     "humerus's 0.6 mm cortex is 150-300 HU at 1 mm voxels; without it the bone falls apart)"),
      number_option("max_hole_mm3", sep.max_hole_mm3, 0.0, 1e6, "mm3",
                    "bone separation: enclosed holes of the bone mask up to this size are bone (0: none filled)"),
      number_option("thickness_jump_ratio", sep.thickness_jump_ratio, 0.0, 0.99, "",
                    "bone separation: split where the inscribed-ball thickness drops below this fraction of the "
                    "thicker side's (a thin blade or a folded forearm against the humerus; 0: no such split)"),
      number_option("min_split_depth_voxels", sep.min_split_depth_voxels, 0.0, 10.0, "voxels",
                    "bone separation: a constriction splits when the thinner side's thickness exceeds the saddle's "
                    "by this many voxel sizes"),
      number_option("bend_turn_deg", sep.bend_turn_deg, 0.0, 180.0, "deg",
                    "bone separation: cut a limb piece where its centreline turns sharper than this (bones touching "
                    "at a joint without a gap; 0: no such cut)"),
      number_option("contact_mm", est.geometric.hinge_patch.contact_mm, 0.1, 50.0, "mm",
                    "hinges: a bone surface point within this distance of the adjacent bone faces the joint"),
      number_option("ball_contact_mm", est.geometric.ball_patch.contact_mm, 0.1, 50.0, "mm",
                    "ball joints (shoulder): the humeral head's patch, points within this distance of the girdle "
                    "bones; wide enough to take most of the head"),
      number_option("ball_end_cap_fraction", est.geometric.ball_end_cap_fraction, 0.0, 1.0, "",
                    "ball joints (shoulder): fit a sphere to the humeral head, the humerus's surface within this "
                    "fraction of its length of its end toward the girdle (0: an ellipsoid on the contact patch)"),
      number_option("ball_cap_min_half_angle_deg", est.geometric.ball_cap_min_half_angle_deg, 0.0, 180.0, "deg",
                    "ball joints: the head's cap is complete when its sphere spans at least this half-angle (else "
                    "the contact patch)"),
      number_option("end_radius_mm", est.geometric.hinge_patch.end_radius_mm, 0.0, 200.0, "mm",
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
    // The second scan: its int16 volume and masks while its bones are tracked.
    std::uint64_t second = 0;
    if (c.header && !c.options.text("second_pose").empty())
      second = static_cast<std::uint64_t>(c.header->geometry.voxel_count()) * 5;
    return MemoryEstimate{(256ull << 20) + second, 64ull << 20};
  };
  s.run = [](StageContext& c) {
    const auto t0 = clock_type::now();
    std::optional<Plane> plane;
    if (c.artifacts.has("symmetry_plane")) plane = c.artifacts.get<Plane>("symmetry_plane");

    // Bones.
    const std::string landmarks = c.options.text("landmarks");
    const std::vector<rig::BoneSeed> seeds = read_seeds(landmarks);
    const SeparatedBoneMask separated = separated_bone(c, plane, seeds);
    const LabelMap& mask = separated.mask;
    const rig::BoneSeparationResult& sep = separated.separation;
    c.run_dir.write_output("bones.json", sep.to_json().dump(2) + "\n");
    for (const auto& w : sep.warnings) c.warnings.push_back(w);
    const std::vector<NamedBoneMesh> bone_meshes = named_bone_meshes(sep);
    c.artifacts.put("bone_meshes", bone_meshes);  // the wingbeat moves them
    write_bone_segmentation(c.run_dir, sep.labels, sep, bone_meshes, "bones.seg.nrrd");
    if (const std::string format = c.options.text("bone_mesh_format"); format != "none")
      write_named_bone_meshes(c.run_dir, bone_meshes, sep, format);

    // Joints.
    const std::string second_file = c.options.text("second_pose");
    std::optional<SecondPoseMask> second;
    if (!second_file.empty()) second = read_second_pose_mask(c, second_file);
    const std::string second_name = fmt::format("the second pose ({})", second_file);
    const rig::JointEstimation est =
        rig::estimate_joints(sep, second ? &second->mask : nullptr, estimation_options(c.options),
                             sub_progress(c.progress, 0.5, 0.9), second_name);
    for (const auto& w : est.warnings) c.warnings.push_back(w);
    if (est.second_pose)
      write_bone_segmentation(c.run_dir, est.second_pose->tracking.labels, sep, bone_meshes,
                              "second_pose_bones.seg.nrrd");
    write_joint_outputs(c, est, landmarks, second_file, plane.has_value());
    if (est.second_pose) c.artifacts.put("second_pose", SecondPose{second_file, est.second_pose_centres()});
    write_rig(c, est, sep, plane);
    if (c.options.boolean("picture"))
      render_pictures(c, est, sep, bone_meshes, second_file);
    else
      c.metrics["images"] = nlohmann::json::array();

    // Metrics.
    c.metrics["second_pose"] = second_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(second_file);
    c.metrics["functional_fits"] =
        second ? functional_metrics(est, *second)
               : nlohmann::json("not run: one scan only (rig.second_pose empty); geometric fits only");
    c.metrics["geometric_ms"] = est.geometric_ms;
    c.metrics["rule_joints_ms"] = est.rule_ms;
    c.metrics["bones_found"] = sep.bones.size();
    c.metrics["bones_named"] = sep.named_count();
    c.metrics["bones_missing"] = sep.missing;
    c.metrics["connected_pieces"] = sep.connected_pieces;
    c.metrics["landmarks"] = seeds.size();
    c.metrics["joints_total"] = est.joints.size();
    c.metrics["joints_identifiable"] = est.centres().size();
    c.metrics["joints_unidentifiable"] = est.unidentifiable();
    c.metrics["midsagittal_plane"] = plane ? "symmetry_plane" : "estimated";
    c.metrics["truth"] = nullptr;
    if (!c.truth.empty()) {
      const nlohmann::json truth_doc = nlohmann::json::parse(read_file(c.truth));
      nlohmann::json truth = rig::joint_errors_against_truth(est, rig::truth_joint_centres(truth_doc),
                                                             surface::distance_voxel_size_mm(mask.geometry));
      c.metrics["root_offset_mm"] = truth["root_offset_mm"];
      truth["file"] = c.truth.string();
      // The names, when the truth's bone label map lies beside it (the phantom writes labels_bones.nrrd).
      const auto bone_labels = c.truth.parent_path() / "labels_bones.nrrd";
      truth["naming"] = nullptr;
      if (std::filesystem::exists(bone_labels))
        truth["naming"] =
            rig::check_names_against_truth(sep, io::read_label_map(bone_labels), rig::truth_bone_names(truth_doc))
                .to_json();
      c.metrics["truth"] = truth;
    }
    c.metrics["seconds"] = std::chrono::duration<double>(clock_type::now() - t0).count();
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
