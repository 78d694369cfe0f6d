// Stage `wingbeat`: the rig moved through a wingbeat cycle (docs/wingbeat.md). The joint-angle curves (the
// starling's after Dial, Goslow & Jenkins 1991, or a user's) are converted to the rig as the prior; the wrist,
// wingtip and elbow paths come from a marker file (.trc or CSV) or, without one, from forward kinematics of the
// curves; each wing is fitted over the whole cycle (motion/cycle_ik.h) beside the per-frame baseline; the girdle
// spreads the shoulders and the patagium chain follows the chord. Outputs under wingbeat/: joint_angles.csv,
// markers_fit.csv, motion.json, skeleton.bvh, skeleton.pvd with skeleton/skeleton_NNNN.vtp, paths.trc (the
// fitted paths' measured side), and the metrics.
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "io/mesh_writer.h"
#include "io/pvd_collection.h"
#include "motion/body_frame.h"
#include "motion/bone_attachment.h"
#include "motion/bvh_export.h"
#include "motion/marker_csv.h"
#include "motion/marker_scaling.h"
#include "motion/trc_file.h"
#include "motion/wingbeat.h"
#include "motion/wingbeat_cycles.h"
#include "pipeline/stages/bone_outputs.h"
#include "pipeline/stages/rig_input.h"
#include "pipeline/stages/stages.h"
#include "pipeline/stages/wingbeat_report.h"

namespace ivorybill::pipeline::stages {
namespace {

using clock_type = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

const std::vector<std::string>& marker_roles() {
  static const std::vector<std::string> roles = {"l_shoulder", "l_elbow", "l_wrist",   "l_wingtip", "r_shoulder",
                                                 "r_elbow",    "r_wrist", "r_wingtip", "dorsal"};
  return roles;
}

motion::LengthUnit units_option(const StageContext& c) {
  motion::LengthUnit u = motion::LengthUnit::mm;
  motion::parse_length_unit(c.options.text("marker_units"), u);
  return u;
}

std::string role_name(const NameFields& names, const std::string& role) {
  const auto it = names.find(role);
  return it == names.end() ? role : it->second;
}

// The record in the rig's frame, resampled to the cycle's frames: body frame (from the body markers when the
// record is in the lab), cycles cut and phase-averaged (or the record taken as one cycle), scaled to the rig.
struct MeasuredMarkers {
  std::map<rig::Side, motion::WingMarkers> wings;
  double period_s = 0.0;
  nlohmann::json metrics;
};

MeasuredMarkers read_markers(StageContext& c, const rig::Rig& rig, const std::vector<rig::Side>& sides,
                             std::size_t frames) {
  const std::filesystem::path file = c.options.text("markers");
  const NameFields& names = c.options.names("marker_names");
  MeasuredMarkers out;
  motion::MarkerSeries series;
  const std::string ext = file.extension().string();
  if (ext == ".trc") {
    const motion::TrcRecord trc = motion::read_trc(file);
    series = trc.markers;
    out.metrics["file_units"] = motion::unit_name(trc.file_units);
    out.metrics["data_rate_hz"] = trc.data_rate_hz;
  } else if (ext == ".csv") {
    series = motion::read_marker_csv(file, units_option(c));
    out.metrics["file_units"] = c.options.text("marker_units");
  } else {
    throw InvalidInputError(
        fmt::format("wingbeat.markers: {}: a marker file is .trc (OpenSim) or .csv", file.string()));
  }
  out.metrics["file"] = file.string();
  out.metrics["frames_in_file"] = series.frame_count();
  // Every marker the fit uses must be in the file (the error lists the file's names and the nearest one).
  std::vector<std::string> used;
  for (rig::Side s : sides)
    for (const char* p : {"shoulder", "elbow", "wrist", "wingtip"}) {
      const std::string role = std::string(s == rig::Side::left ? "l_" : "r_") + p;
      const std::string name = role_name(names, role);
      if (series.find(name) >= 0)
        used.push_back(role);
      else if (std::string(p) == "wrist" || names.count(role))
        series.index(name);  // throws, naming the file's markers and the nearest
    }
  if (c.options.text("marker_frame") == "lab") {
    motion::BodyFrameOptions bo;
    bo.markers = {role_name(names, "l_shoulder"), role_name(names, "r_shoulder"), role_name(names, "dorsal")};
    const motion::BodyFrameSeries b = motion::to_body_frame(series, bo);
    series = b.body;
    out.metrics["frames_without_body_markers"] = b.frames_without_body_marker;
    out.metrics["frames_degenerate_body_frame"] = b.frames_degenerate;
  }
  // Cycles.
  motion::MarkerSeries cycle;
  if (c.options.text("cycles") == "average") {
    motion::CycleOptions co;
    co.frames_per_cycle = frames;
    co.reference_marker = role_name(names, sides.front() == rig::Side::left ? "l_wrist" : "r_wrist");
    const motion::WingbeatCycles wc = motion::cut_wingbeat_cycles(series, co);
    cycle = wc.average.mean;
    out.period_s = wc.mean_cycle_s;
    out.metrics["cycles"] = wc.cycles.size();
    out.metrics["cycles_rejected"] = wc.cycles_rejected;
    out.metrics["period_autocorrelation_s"] = wc.period.period_s;
    out.metrics["period_correlation"] = wc.period.correlation;
  } else {
    // The record is one cycle: resampled to the frames over its duration plus one sample interval.
    const double t0 = series.time_s.front();
    const double dt = (series.time_s.back() - t0) / static_cast<double>(series.frame_count() - 1);
    out.period_s = series.time_s.back() - t0 + dt;
    cycle.names = series.names;
    cycle.source = series.source;
    for (std::size_t f = 0; f < frames; ++f) {
      const double t = t0 + out.period_s * static_cast<double>(f) / static_cast<double>(frames);
      cycle.time_s.push_back(t - t0);
      std::vector<glm::dvec3> row(series.marker_count(), glm::dvec3(kNaN));
      for (std::size_t m = 0; m < series.marker_count(); ++m) {
        glm::dvec3 p;
        if (motion::interpolate_marker(series, m, std::min(t, series.time_s.back()), 8, p)) row[m] = p;
      }
      cycle.positions.push_back(std::move(row));
    }
    out.metrics["cycles"] = 1;
  }
  out.metrics["period_s"] = out.period_s;
  // Scale to the specimen.
  if (c.options.boolean("scale_markers")) {
    motion::MarkerScalingOptions so;
    const std::string p = sides.front() == rig::Side::left ? "l_" : "r_";
    so.rig_joints = {p + "shoulder", p + "elbow", p + "wrist", p + "wingtip"};
    so.markers = {role_name(names, p + "shoulder"), role_name(names, p + "elbow"), role_name(names, p + "wrist"),
                  role_name(names, p + "wingtip")};
    const motion::MarkerScale ms = motion::marker_scale(cycle, rig, so);
    cycle = motion::scale_markers(cycle, ms.scale);
    nlohmann::json segments = nlohmann::json::array();
    for (const motion::ScaleSegment& sg : ms.segments)
      segments.push_back({{"from", sg.from}, {"to", sg.to}, {"rig_mm", sg.rig_mm}, {"marker_median_mm", sg.marker_mm}});
    out.metrics["scale"] = {{"factor", ms.scale},
                            {"rule", "the rig's rigid wing segments over the markers' median ones"},
                            {"segments", segments},
                            {"rig_length_mm", ms.rig_length_mm()},
                            {"marker_length_mm", ms.marker_length_mm()}};
  } else {
    out.metrics["scale"] = {{"factor", 1.0}, {"rule", "none (scale_markers false)"}};
  }
  // Body coordinates (x anterior, y left, z dorsal, origin the shoulders' midpoint) into the rig's LPS.
  cycle = motion::body_to_specimen(cycle, rig.axes, motion::rig_shoulder_midpoint(rig));
  nlohmann::json missing = nlohmann::json::object();
  for (rig::Side s : sides) {
    const std::string p = s == rig::Side::left ? "l_" : "r_";
    motion::WingMarkers wm;
    wm.frames.assign(frames, {glm::dvec3(kNaN), glm::dvec3(kNaN), glm::dvec3(kNaN), glm::dvec3(kNaN)});
    for (int point = 0; point < motion::kWingPointCount; ++point) {
      const std::string role = p + motion::wing_point_name(static_cast<motion::WingPoint>(point));
      const int m = cycle.find(role_name(names, role));
      if (m < 0) continue;
      std::size_t count = 0;
      for (std::size_t f = 0; f < frames; ++f) {
        wm.frames[f][static_cast<std::size_t>(point)] = cycle.positions[f][static_cast<std::size_t>(m)];
        count += cycle.missing(f, static_cast<std::size_t>(m)) ? 1 : 0;
      }
      if (count == frames)
        throw InvalidInputError(
            fmt::format("{}: marker '{}' ({}) is missing in every frame", file.string(), role_name(names, role), role));
      missing[role] = count;
    }
    out.wings[s] = std::move(wm);
  }
  out.metrics["missing_samples_after_resampling"] = missing;
  return out;
}

std::vector<rig::Side> sides_option(const StageContext& c) {
  const std::string s = c.options.text("sides");
  if (s == "left") return {rig::Side::left};
  if (s == "right") return {rig::Side::right};
  return {rig::Side::left, rig::Side::right};
}

motion::WingbeatOptions wingbeat_options(const StageContext& c) {
  motion::WingbeatOptions o;
  o.frames = static_cast<std::size_t>(c.options.integer("frames"));
  o.period_s = c.options.number("period_s");
  o.sides = sides_option(c);
  o.girdle = c.options.boolean("girdle");
  o.girdle_options.coracoid = c.options.text("girdle_coracoid") == "slide" ? motion::GirdleOptions::Coracoid::slide
                                                                           : motion::GirdleOptions::Coracoid::swing;
  o.patagium_chain = c.options.boolean("patagium_chain");
  o.ik.marker_sd_mm = c.options.number("marker_sd_mm");
  o.ik.prior_sd_deg = c.options.number("prior_sd_deg");
  o.ik.smoothness_sd_deg = c.options.number("smoothness_sd_deg");
  return o;
}

// joint_angles.csv: per frame the time and phase, then per wing each dof (deg), its sd and its markers-only sd,
// then the fit in the literature's body-frame angles.
std::string joint_angles_csv(const motion::Wingbeat& wb, const std::vector<motion::WingChain>& chains) {
  std::string head = "frame,time_s,phase";
  for (const motion::WingChain& ch : chains) {
    for (int d = 0; d < motion::kWingDofCount; ++d) {
      const std::string n = ch.dof_name(d);
      head += fmt::format(",{0}_deg,{0}_sd_deg,{0}_markers_only_sd_deg", n);
    }
    for (const char* b :
         {"humeral_elevation", "humeral_protraction", "humeral_rotation", "elbow_included", "wrist_included"})
      head += fmt::format(",{}{}_deg", ch.prefix(), b);
  }
  std::string out = head + "\n";
  const std::size_t n = wb.cycle.frame_count();
  auto num = [](double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::isinf(v) ? "inf" : ""; };
  for (std::size_t f = 0; f < n; ++f) {
    out += fmt::format("{},{:.6g},{:.6g}", f, wb.cycle.time_s(f), static_cast<double>(f) / n);
    for (const motion::WingFit& w : wb.wings) {
      for (int d = 0; d < motion::kWingDofCount; ++d)
        out += fmt::format(",{:.6g},{},{}", w.fit.angles[f][d], num(w.fit.sd_deg[f][d]),
                           num(w.fit.markers_only_sd_deg[f][d]));
      const motion::BodyWingAngles& b = w.fitted_body[f];
      out += fmt::format(",{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}", b.elevation_deg, b.protraction_deg, b.rotation_deg,
                         b.elbow_included_deg, b.wrist_included_deg);
    }
    out += "\n";
  }
  return out;
}

// markers_fit.csv: one row per frame and fitted marker: measured, fitted, residual, shortfall.
std::string markers_fit_csv(const motion::Wingbeat& wb, const std::vector<motion::WingChain>& chains) {
  std::string out =
      "frame,time_s,marker,measured_x,measured_y,measured_z,fitted_x,fitted_y,fitted_z,residual_mm,"
      "shortfall_mm\n";
  for (std::size_t k = 0; k < wb.wings.size(); ++k) {
    const motion::WingFit& w = wb.wings[k];
    for (std::size_t f = 0; f < w.markers.frames.size(); ++f)
      for (int p = 1; p < motion::kWingPointCount; ++p) {
        const glm::dvec3 m = w.markers.frames[f][static_cast<std::size_t>(p)];
        if (!std::isfinite(m.x)) continue;
        const glm::dvec3 off = w.shoulder_offsets.empty() ? glm::dvec3(0.0) : w.shoulder_offsets[f];
        const glm::dvec3 fit = chains[k].point(w.fit.angles[f], static_cast<motion::WingPoint>(p), off);
        out += fmt::format("{},{:.6g},{}{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", f,
                           wb.cycle.time_s(f), chains[k].prefix(),
                           motion::wing_point_name(static_cast<motion::WingPoint>(p)), m.x, m.y, m.z, fit.x, fit.y,
                           fit.z, w.fit.residual_mm[f][static_cast<std::size_t>(p)],
                           w.fit.shortfall_mm[f][static_cast<std::size_t>(p)]);
      }
  }
  return out;
}

// The measured paths as a .trc in body coordinates (x anterior, y left, z dorsal, mm from the shoulders'
// midpoint: what wingbeat.markers reads with marker_frame body), so the file can be fitted again or edited.
std::string paths_trc(const motion::Wingbeat& wb, const std::vector<motion::WingChain>& chains, const rig::Rig& rig) {
  motion::MarkerSeries s;
  s.source = "forward kinematics of the joint-angle curves on the rig";
  for (const motion::WingChain& ch : chains)
    for (int p = 0; p < motion::kWingPointCount; ++p)
      s.names.push_back(ch.prefix() + motion::wing_point_name(static_cast<motion::WingPoint>(p)));
  const glm::dvec3 origin = motion::rig_shoulder_midpoint(rig);
  const rig::SpecimenAxes& a = rig.axes;
  for (std::size_t f = 0; f < wb.cycle.frame_count(); ++f) {
    s.time_s.push_back(wb.cycle.time_s(f));
    std::vector<glm::dvec3> row;
    for (const motion::WingFit& w : wb.wings)
      for (int p = 0; p < motion::kWingPointCount; ++p) {
        const glm::dvec3 d = w.markers.frames[f][static_cast<std::size_t>(p)] - origin;
        row.push_back({glm::dot(d, a.anterior), glm::dot(d, a.left), glm::dot(d, a.dorsal)});
      }
    s.positions.push_back(std::move(row));
  }
  return motion::write_trc_text(s, static_cast<double>(wb.cycle.frame_count()) / wb.cycle.period_s, "paths.trc");
}

// A stick skeleton for a frame when there are no bone meshes: a thin hexagonal prism along each bone.
TriMesh stick_skeleton(const motion::MotionCycle& cycle, std::size_t frame, double radius_mm) {
  TriMesh m;
  constexpr int kSides = 6;
  for (std::size_t j = 0; j < cycle.joints.size(); ++j) {
    if (cycle.joints[j].parent.empty()) continue;
    const glm::dvec3 a = cycle.position(frame, static_cast<std::size_t>(cycle.index(cycle.joints[j].parent)));
    const glm::dvec3 b = cycle.position(frame, j);
    const glm::dvec3 axis = b - a;
    if (glm::length(axis) < 1e-6) continue;
    const glm::dvec3 u = glm::normalize(axis);
    glm::dvec3 v = glm::cross(u, std::abs(u.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0));
    v = glm::normalize(v);
    const glm::dvec3 w = glm::cross(u, v);
    const auto base = static_cast<std::int32_t>(m.vertices.size());
    for (int k = 0; k < kSides; ++k) {
      const double t = 6.283185307179586 * k / kSides;
      const glm::dvec3 r = radius_mm * (std::cos(t) * v + std::sin(t) * w);
      m.vertices.push_back(a + r);
      m.vertices.push_back(b + r);
    }
    for (int k = 0; k < kSides; ++k) {
      const std::int32_t i0 = base + 2 * k, i1 = base + 2 * ((k + 1) % kSides);
      m.triangles.push_back({i0, i1, i0 + 1});
      m.triangles.push_back({i1, i1 + 1, i0 + 1});
    }
  }
  return m;
}

// skeleton.pvd and skeleton/skeleton_NNNN.vtp: the rig's bone meshes moved rigidly with their joints (or, with no
// bone meshes, a stick skeleton).
nlohmann::json write_skeleton_series(StageContext& c, const motion::MotionCycle& cycle,
                                     const std::vector<NamedBoneMesh>* bones) {
  std::vector<std::pair<const NamedBoneMesh*, int>> attached;
  int unattached = 0;
  if (bones)
    for (const NamedBoneMesh& b : *bones) {
      const motion::BoneAttachment a = motion::attach_bone(b.name, cycle);
      if (a.joint_index < 0) {
        ++unattached;
        continue;
      }
      attached.emplace_back(&b, a.joint_index);
    }
  if (unattached > 0)
    c.warnings.push_back(
        fmt::format("wingbeat: {} bone mesh(es) ride on no joint of the rig and are left out of "
                    "skeleton.pvd (unnamed pieces, or bones whose joints the rig lacks)",
                    unattached));
  std::vector<io::PvdEntry> entries;
  for (std::size_t f = 0; f < cycle.frame_count(); ++f) {
    TriMesh frame_mesh;
    if (attached.empty()) {
      frame_mesh = stick_skeleton(cycle, f, 0.6);
    } else {
      for (const auto& [bone, joint] : attached) {
        const TriMesh moved = motion::moved_bone(bone->mesh, cycle, f, static_cast<std::size_t>(joint));
        const auto base = static_cast<std::int32_t>(frame_mesh.vertices.size());
        frame_mesh.vertices.insert(frame_mesh.vertices.end(), moved.vertices.begin(), moved.vertices.end());
        for (auto t : moved.triangles) frame_mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
      }
    }
    const std::string rel = fmt::format("wingbeat/skeleton/skeleton_{:04d}.vtp", f);
    io::write_mesh(c.run_dir.output_path(rel), frame_mesh, io::MeshFormat::vtp,
                   {{"units", "mm"}, {"frame", "LPS"}, {"time_s", fmt::format("{}", cycle.time_s(f))}});
    c.run_dir.record_output(rel);
    entries.push_back({cycle.time_s(f), 0, c.run_dir.output_path(rel)});
  }
  io::write_pvd(c.run_dir.output_path("wingbeat/skeleton.pvd"), entries);
  c.run_dir.record_output("wingbeat/skeleton.pvd");
  return {{"frames", cycle.frame_count()},
          {"bones_moved", attached.size()},
          {"bones_left_out", unattached},
          {"stick_skeleton", attached.empty()}};
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  int n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x * x, ++n;
  return n ? std::sqrt(s / n) : kNaN;
}

nlohmann::json wing_metrics(const motion::WingFit& w, const motion::WingChain& chain, const motion::Wingbeat& wb,
                            const motion::CycleIkOptions& ik) {
  nlohmann::json per_marker = nlohmann::json::object();
  for (int p = 1; p < motion::kWingPointCount; ++p) {
    std::vector<double> r;
    double mx = 0.0, short_max = 0.0;
    int short_frames = 0;
    for (std::size_t f = 0; f < w.fit.residual_mm.size(); ++f) {
      const double e = w.fit.residual_mm[f][static_cast<std::size_t>(p)];
      if (!std::isfinite(e)) continue;
      r.push_back(e);
      mx = std::max(mx, e);
      const double s = w.fit.shortfall_mm[f][static_cast<std::size_t>(p)];
      short_max = std::max(short_max, s);
      short_frames += s > 0.0;
    }
    if (r.empty()) continue;
    per_marker[chain.prefix() + motion::wing_point_name(static_cast<motion::WingPoint>(p))] = {
        {"rms_mm", rms(r)}, {"max_mm", mx}, {"frames_unreachable", short_frames}, {"max_shortfall_mm", short_max}};
  }
  nlohmann::json dofs = nlohmann::json::object();
  const auto how = motion::determination(w.fit, ik);
  for (int d = 0; d < motion::kWingDofCount; ++d) {
    double lo = 1e9, hi = -1e9, sd_max = 0.0, mo_max = 0.0;
    for (std::size_t f = 0; f < w.fit.angles.size(); ++f) {
      lo = std::min(lo, w.fit.angles[f][d]);
      hi = std::max(hi, w.fit.angles[f][d]);
      if (std::isfinite(w.fit.sd_deg[f][d])) sd_max = std::max(sd_max, w.fit.sd_deg[f][d]);
      mo_max = std::max(mo_max, w.fit.markers_only_sd_deg[f][d]);
    }
    const rig::AngleRange r = chain.limits(d);
    dofs[chain.dof_name(d)] = {
        {"what", motion::wing_dof_info(d).description},
        {"range_deg", {lo, hi}},
        {"limits_deg", {r.min_deg, r.max_deg}},
        {"limit_margin_deg", std::min(lo - r.min_deg, r.max_deg - hi)},
        {"sd_max_deg", sd_max},
        {"markers_only_sd_max_deg", std::isfinite(mo_max) ? nlohmann::json(mo_max) : nlohmann::json("not decided")},
        {"decided_by", motion::determination_name(how[static_cast<std::size_t>(d)])},
        {"closure_deg", w.fit.closure_deg[static_cast<std::size_t>(d)]}};
  }
  const std::vector<double> chords = motion::shoulder_wrist_chords_mm(wb.cycle, chain.prefix());
  nlohmann::json m = {{"markers_from_curves", w.markers_from_curves},
                      {"marker_rms_mm", w.fit.marker_rms_mm},
                      {"marker_max_mm", w.fit.marker_max_mm},
                      {"markers", per_marker},
                      {"missing_samples", w.fit.missing_samples},
                      {"dofs", dofs},
                      {"held_at_limit", w.fit.held_at_limit},
                      {"jitter_deg", motion::jitter_deg(w.fit.angles)},
                      {"iterations", w.fit.iterations},
                      {"solve_ms", 1e3 * w.fit.solve_seconds},
                      {"covariance_ms", 1e3 * w.fit.covariance_seconds},
                      {"converged", w.fit.converged},
                      {"solver", w.fit.report},
                      {"chord_min_mm", *std::min_element(chords.begin(), chords.end())},
                      {"chord_max_mm", *std::max_element(chords.begin(), chords.end())},
                      {"chord_change_percent", motion::chord_change_percent(chords)}};
  if (w.baseline)
    m["per_frame_baseline"] = {
        {"marker_rms_mm", w.baseline->marker_rms_mm},
        {"jitter_deg", motion::jitter_deg(w.baseline->angles)},
        {"solve_ms", 1e3 * w.baseline->solve_seconds},
        {"closure_deg_max", *std::max_element(w.baseline->closure_deg.begin(), w.baseline->closure_deg.end())},
        {"jitter_ratio_whole_over_baseline",
         motion::jitter_deg(w.fit.angles) / motion::jitter_deg(w.baseline->angles)}};
  return m;
}

}  // namespace

StageDefinition wingbeat_stage() {
  StageDefinition s;
  s.name = "wingbeat";
  s.version = 1;
  s.summary =
      "the rig moved through a wingbeat: joint-angle curves as the prior, marker paths fitted over the whole cycle "
      "(Ceres), the girdle and the patagium chain -> wingbeat/joint_angles.csv, markers_fit.csv, motion.json, "
      "skeleton.bvh, skeleton.pvd";
  s.consumes = {};
  s.optional_consumes = {"rig", "bone_meshes"};
  s.produces = {"motion_cycle"};  // the skinning moves the skin with it
  const motion::CycleIkOptions ik;
  s.options = {
      rig_file_option(),
      input_path_option("curves",
                        "joint-angle curves (YAML, docs/kinematics_curves.md), e.g. "
                        "data_samples/kinematics/dial1991_starling.yaml"),
      input_path_option("markers",
                        "wrist, wingtip (and elbow, shoulder) paths: an OpenSim .trc or a CSV with a header; empty: "
                        "the paths forward kinematics of the curves makes on the rig"),
      name_fields_option("marker_names", {}, marker_roles(),
                         "which marker of the file is which point, e.g. {l_wrist: LWRIST, l_wingtip: LTIP, "
                         "l_shoulder: LSHO, r_shoulder: RSHO, dorsal: BACK}; a point not given is the marker "
                         "named as the point"),
      choice_option("marker_units", "mm", {"mm", "cm", "m"}, "the units of a CSV marker file (a .trc names its own)"),
      choice_option(
          "marker_frame", "body", {"body", "lab"},
          "body: the markers are in body coordinates (x anterior, y left, z dorsal, mm from the shoulders' "
          "midpoint); lab: turned into the body frame per frame from both shoulder markers and the dorsal one"),
      choice_option("cycles", "average", {"average", "one"},
                    "average: the period found from the data, the record cut into cycles and phase-averaged; one: the "
                    "record is one cycle"),
      boolean_option("scale_markers", true,
                     "scale the markers to the rig by (shoulder-wrist + wrist-wingtip) lengths (the scale in the "
                     "metrics)"),
      choice_option("sides", "both", {"both", "left", "right"}, "the wings to move"),
      integer_option("frames", 120, 3, 10000, "", "frames per cycle"),
      number_option("period_s", 0.125, 1e-3, 100.0, "s",
                    "the cycle's duration when the paths come from the curves (8 Hz, within the pigeon's 6.1-9.6 Hz, "
                    "Berg & Biewener 2008 [E for a woodpecker]); a marker record gives its own"),
      number_option("marker_sd_mm", ik.marker_sd_mm, 1e-4, 100.0, "mm", "the markers' expected error (weights them)"),
      number_option("prior_sd_deg", ik.prior_sd_deg, 0.01, 1000.0, "deg",
                    "how far an angle may stray from the curves (the prior's weight)"),
      number_option("smoothness_sd_deg", ik.smoothness_sd_deg, 1e-4, 1000.0, "deg",
                    "sd of an angle's second difference at 100 frames a cycle (temporal smoothness)"),
      boolean_option("girdle", true, "the shoulders spread as the humerus rises (furcula spring)"),
      choice_option("girdle_coracoid", "swing", {"swing", "slide"},
                    "how the coracoid follows its spreading shoulder: swing (it turns about its sternal end, so the "
                    "shoulders also drop a little) or slide (it moves outward rigidly, its sternal end along the "
                    "sternum; the shoulders' midpoint stays put, as a body frame built on shoulder markers assumes)"),
      boolean_option("patagium_chain", true, "the stretchable joint chain of the patagium's leading edge"),
      choice_option("bvh_axes", "y_up", {"y_up", "lps"},
                    "skeleton.bvh's axes: y_up (X left, Y dorsal, Z anterior: Blender's importer makes dorsal +Z) or "
                    "the scan's LPS"),
      choice_option("bvh_units", "m", {"m", "mm"}, "skeleton.bvh's length unit"),
      boolean_option("pictures", true, "the report's plots and filmstrip (the filmstrip needs a display)"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{128ull << 20, 0}; };
  s.run = [](StageContext& c) {
    const auto t0 = clock_type::now();
    const rig::Rig rig = read_rig(c, "wingbeat");
    const std::string curves_file = c.options.text("curves");
    if (curves_file.empty())
      throw ConfigError(
          "wingbeat.curves is empty: give joint-angle curves, e.g. data_samples/kinematics/dial1991_starling.yaml");
    const motion::JointAngleCurves curves = motion::load_joint_angle_curves(curves_file);
    motion::WingbeatOptions options = wingbeat_options(c);
    std::vector<motion::WingChain> chains;
    for (rig::Side side : options.sides) chains.emplace_back(rig, side, /*need_wingtip=*/false);
    report_progress(c.progress, "markers", 0.05);
    std::map<rig::Side, motion::WingMarkers> measured;
    if (!c.options.text("markers").empty()) {
      MeasuredMarkers mm = read_markers(c, rig, options.sides, options.frames);
      measured = std::move(mm.wings);
      options.period_s = mm.period_s;
      c.metrics["marker_file"] = mm.metrics;
    }
    report_progress(c.progress, "whole-cycle IK", 0.15);
    const motion::Wingbeat wb = motion::fit_wingbeat(rig, curves, measured, options);
    c.artifacts.put("motion_cycle", wb.cycle);
    for (const auto& w : wb.warnings) c.warnings.push_back(w);
    const double fit_seconds = seconds_since(t0);

    report_progress(c.progress, "outputs", 0.5);
    c.run_dir.write_output("wingbeat/joint_angles.csv", joint_angles_csv(wb, chains));
    c.run_dir.write_output("wingbeat/markers_fit.csv", markers_fit_csv(wb, chains));
    if (measured.empty()) c.run_dir.write_output("wingbeat/paths.trc", paths_trc(wb, chains, rig));
    nlohmann::json motion_json = motion::motion_to_json(wb.cycle);
    motion_json["source"] = {{"curves", curves.name}, {"curves_file", curves_file}};
    c.run_dir.write_output("wingbeat/motion.json", motion_json.dump(1) + "\n");
    motion::BvhOptions bo;
    bo.axes = c.options.text("bvh_axes") == "lps" ? motion::BvhAxes::lps : motion::BvhAxes::y_up;
    bo.units = c.options.text("bvh_units") == "mm" ? motion::BvhUnits::millimetres : motion::BvhUnits::metres;
    c.run_dir.write_output("wingbeat/skeleton.bvh", motion::bvh_text(wb.cycle, bo));
    const std::vector<NamedBoneMesh>* bones = c.options.text("rig_file").empty() && c.artifacts.has("bone_meshes")
                                                  ? &c.artifacts.get<std::vector<NamedBoneMesh>>("bone_meshes")
                                                  : nullptr;
    report_progress(c.progress, "skeleton series", 0.6);
    c.metrics["skeleton_series"] = write_skeleton_series(c, wb.cycle, bones);

    // Metrics.
    nlohmann::json wings = nlohmann::json::object();
    for (std::size_t k = 0; k < wb.wings.size(); ++k)
      wings[chains[k].prefix() + "wing"] = wing_metrics(wb.wings[k], chains[k], wb, options.ik);
    c.metrics["wings"] = wings;
    c.metrics["curves"] = {
        {"name", curves.name}, {"file", curves_file}, {"downstroke_fraction", curves.downstroke_fraction}};
    c.metrics["frames"] = options.frames;
    c.metrics["period_s"] = wb.cycle.period_s;
    c.metrics["rig"] = c.options.text("rig_file").empty() ? "the rig stage's" : c.options.text("rig_file");
    if (wb.girdle) {
      double gap_min = 1e9, gap_max = 0.0;
      const int l = wb.cycle.index("l_shoulder"), r = wb.cycle.index("r_shoulder");
      for (std::size_t f = 0; f < wb.cycle.frame_count(); ++f) {
        const double g = glm::length(wb.cycle.position(f, static_cast<std::size_t>(l)) -
                                     wb.cycle.position(f, static_cast<std::size_t>(r)));
        gap_min = std::min(gap_min, g), gap_max = std::max(gap_max, g);
      }
      c.metrics["girdle"] = {{"shoulder_gap_min_mm", gap_min},
                             {"shoulder_gap_max_mm", gap_max},
                             {"model_rest_gap_mm", wb.girdle->rest_gap_mm()},
                             {"model_spread_gap_mm", wb.girdle->spread_gap_mm()},
                             {"rule",
                              "the shoulder spacing spreads as the starling's furcula (11.5 -> 19 mm, Jenkins, "
                              "Dial & Goslow 1988) scaled by the rig's rest spacing"}};
    }
    nlohmann::json chains_json = nlohmann::json::object();
    for (const auto& [prefix, pc] : wb.chains) {
      nlohmann::json keys = nlohmann::json::array();
      for (const auto& k : pc.pose_keys())
        keys.push_back({{"pose", k.pose}, {"chord_mm", k.chord_mm}, {"scale", k.scale}, {"slack", k.slack}});
      chains_json[prefix + "patagium"] = {{"bones", pc.bone_count()}, {"poses", keys}};
    }
    c.metrics["patagium_chain"] = chains_json;
    c.metrics["fit_seconds"] = fit_seconds;
    if (c.options.boolean("pictures")) {
      report_progress(c.progress, "pictures", 0.7);
      c.metrics["images"] = write_wingbeat_pictures(c, wb, chains, curves, bones);
    }
    c.metrics["seconds"] = seconds_since(t0);
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
