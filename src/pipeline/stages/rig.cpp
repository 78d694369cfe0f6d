// Stage `rig`: the bone mask split into named bones (rig/bone_separation.h), the geometric joint centres
// of the wings (rig/joint_centres.h) and, when those centres suffice, the skeleton rig (rig/rig_model.h).
// Outputs: bones.json (the separation: names, volumes, missing bones), joints.json (every joint of the
// table; an unidentifiable one has centre null and its reason, never a number), joints.mrk.json (the
// identifiable centres as 3D Slicer markups) and rig.json when the rig can be built.
// Uses the "symmetry_plane" artifact as the midsagittal plane when a symmetry stage ran before.
// Units: mm, LPS.
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/plane.h"
#include "io/slicer_markups.h"
#include "pipeline/stages/stages.h"
#include "rig/bone_separation.h"
#include "rig/joint_centres.h"
#include "rig/rig_model.h"
#include "surface/surface_distance.h"

namespace ivorybill::pipeline::stages {
namespace {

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

}  // namespace

StageDefinition rig_stage() {
  StageDefinition s;
  s.name = "rig";
  s.summary =
      "bones separated and named, geometric joint centres of the wings, skeleton rig -> bones.json, "
      "joints.json, joints.mrk.json, rig.json";
  s.consumes = {"bone_mask"};
  s.optional_consumes = {"symmetry_plane"};
  s.produces = {};
  s.options = {
      input_path_option("landmarks",
                        "3D Slicer markups (.mrk.json or .fcsv), one point inside each bone named as the "
                        "bone (l_humerus, ...); empty: bones named automatically"),
      input_path_option("second_pose",
                        "a scan of the specimen in another pose for functional joint fits "
                        "(recorded only: functional fits are not implemented in this stage yet)"),
      number_option("contact_mm", 4.0, 0.1, 50.0, "mm",
                    "a bone surface point within this distance of the adjacent bone faces the joint"),
      number_option("end_radius_mm", 10.0, 0.0, 200.0, "mm",
                    "only contact within this distance of the bones' closest ends (0: no limit)"),
      boolean_option("omit_missing_joints", true,
                     "build the rig without the joints whose centres are missing (false: a missing joint is an error)"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{256ull << 20, 64ull << 20}; };
  s.run = [](StageContext& c) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    const LabelMap& mask = c.artifacts.get<LabelMap>("bone_mask");
    std::optional<Plane> plane;
    if (c.artifacts.has("symmetry_plane")) plane = c.artifacts.get<Plane>("symmetry_plane");

    // Landmarks.
    std::vector<rig::BoneSeed> seeds;
    const std::string landmarks = c.options.text("landmarks");
    if (!landmarks.empty())
      for (const auto& p : io::read_slicer_markups(landmarks)) seeds.push_back({p.label, p.position});

    // Bones.
    const rig::BoneSeparationResult sep =
        rig::separate_bones(mask, plane, seeds, rig::BoneSeparationOptions{}, sub_progress(c.progress, 0.0, 0.6));
    c.run_dir.write_output("bones.json", sep.to_json().dump(2) + "\n");
    for (const auto& w : sep.warnings) c.warnings.push_back(w);

    // Joint centres.
    rig::JointCentreOptions jo;
    jo.ball_patch.contact_mm = jo.hinge_patch.contact_mm = c.options.number("contact_mm");
    jo.ball_patch.end_radius_mm = jo.hinge_patch.end_radius_mm = c.options.number("end_radius_mm");
    if (const std::string problem = jo.validate(); !problem.empty())
      throw ConfigError("rig.contact_mm / end_radius_mm: " + problem);
    const auto details = rig::geometric_joint_centre_details(sep, jo);
    report_progress(c.progress, "joint centres", 0.9);

    nlohmann::json joints = nlohmann::json::object();
    std::vector<io::MarkupPoint> points;
    std::map<std::string, glm::dvec3> centres;
    nlohmann::json fits = nlohmann::json::object();
    for (const auto& d : details) {
      const rig::CentreEstimate& e = d.estimate;
      const std::string name = d.spec.joint;
      nlohmann::json j;
      j["method"] = e.method.empty() ? d.fit : e.method;
      j["kind"] = rig::to_string(d.spec.kind);
      j["identifiable"] = e.identifiable;
      if (e.identifiable) {
        j["centre"] = vec_json(e.centre);
        j["sd_mm"] = e.sd_mm();
        j["reason"] = "";
        points.push_back({name, e.centre});
        centres[name] = e.centre;
      } else {
        j["centre"] = nullptr;
        j["sd_mm"] = nullptr;
        j["reason"] = e.reason.empty() ? "not identifiable" : e.reason;
      }
      joints[name] = j;
      fits[name] = d.to_json();
    }
    nlohmann::json doc = {{"format", "ivorybill.joints"},
                          {"version", 1},
                          {"units", "mm"},
                          {"frame", "LPS"},
                          {"midsagittal_plane", plane ? "symmetry_plane" : "estimated from the bone mask"},
                          {"landmarks", landmarks},
                          {"joints", joints},
                          {"fits", fits}};
    c.run_dir.write_output("joints.json", doc.dump(2) + "\n");
    if (!points.empty()) {
      io::write_mrk_json(c.run_dir.output_path("joints.mrk.json"), points, "joint_centres");
      c.run_dir.record_output("joints.mrk.json");
    } else {
      c.warnings.push_back("no joint centre is identifiable; joints.mrk.json not written");
    }

    // Rig.
    rig::SpecimenAxes axes{sep.axes.anterior, sep.axes.left, sep.axes.dorsal};
    rig::RigBuildOptions ro;
    ro.omit_missing = c.options.boolean("omit_missing_joints");
    std::vector<std::string> unidentified;
    for (const auto& d : details)
      if (!d.estimate.identifiable) unidentified.push_back(d.spec.joint);
    c.metrics["rig_built"] = false;
    if (centres.empty()) {
      c.warnings.push_back("rig.json not written: no joint centre is identifiable");
    } else {
      try {
        const rig::Rig r = rig::build_rig(centres, axes, ro);
        if (r.joints.empty()) {
          // Which inputs the rig lacks: the strict build names them (the root and spine come first).
          std::string why = centres.count("root")
                                ? "no rig joint could be placed from the identifiable centres"
                                : "no rig joint could be placed: the rig hangs from 'root', whose centre "
                                  "this stage does not estimate";
          try {
            rig::build_rig(centres, axes, rig::RigBuildOptions{false});
          } catch (const InvalidInputError& strict) {
            std::string what = strict.what();
            if (what.size() > 300) what = what.substr(0, 300) + "...";
            why += " (" + what + ")";
          }
          throw InvalidInputError(why);
        }
        c.run_dir.write_output("rig.json", rig::rig_to_json(r).dump(2) + "\n");
        c.metrics["rig_built"] = true;
        c.metrics["rig_joints"] = r.joints.size();
        c.metrics["rig_warnings"] = r.warnings.size();
      } catch (const InvalidInputError& err) {
        c.warnings.push_back(
            fmt::format("rig.json not written: {} (unidentifiable joints: {}; the geometric fits "
                        "give only shoulders, elbows and wrists)",
                        err.what(), unidentified.empty() ? "none" : fmt::format("{}", fmt::join(unidentified, ", "))));
      }
    }

    // Second pose: recorded, not used.
    const std::string second = c.options.text("second_pose");
    c.metrics["second_pose"] = second.empty() ? nlohmann::json(nullptr) : nlohmann::json(second);
    if (!second.empty())
      c.warnings.push_back("second_pose " + second +
                           " was given but functional joint fits (SCoRE/SARA) are not implemented in this stage yet; "
                           "only the geometric centres are reported");
    c.metrics["functional_fits"] = "not implemented";

    // Metrics.
    c.metrics["bones_found"] = sep.bones.size();
    c.metrics["bones_named"] = sep.named_count();
    c.metrics["bones_missing"] = sep.missing;
    c.metrics["connected_pieces"] = sep.connected_pieces;
    c.metrics["landmarks"] = seeds.size();
    c.metrics["joints_total"] = details.size();
    c.metrics["joints_identifiable"] = centres.size();
    c.metrics["joints_unidentifiable"] = unidentified;
    c.metrics["midsagittal_plane"] = plane ? "symmetry_plane" : "estimated";
    c.metrics["truth"] = nullptr;
    if (!c.truth.empty()) {
      const auto truth = truth_joints(nlohmann::json::parse(read_file(c.truth)));
      const double voxel = surface::distance_voxel_size_mm(mask.geometry);
      nlohmann::json errors = nlohmann::json::object();
      double sum = 0.0, worst = 0.0;
      int n = 0;
      for (const auto& d : details) {
        if (!d.estimate.identifiable) continue;
        const auto it = truth.find(d.spec.joint);
        if (it == truth.end()) continue;
        const double err = glm::length(d.estimate.centre - it->second);
        const double sd = d.estimate.sd_mm();
        errors[d.spec.joint] = {{"error_mm", err},
                                {"error_voxels", err / voxel},
                                {"sd_mm", sd},
                                {"error_over_sd", sd > 0.0 ? nlohmann::json(err / sd) : nlohmann::json(nullptr)}};
        sum += err, worst = std::max(worst, err), ++n;
      }
      c.metrics["truth"] = {{"file", c.truth.string()},
                            {"voxel_size_mm", voxel},
                            {"joints", errors},
                            {"compared", n},
                            {"mean_error_mm", n ? nlohmann::json(sum / n) : nlohmann::json(nullptr)},
                            {"max_error_mm", n ? nlohmann::json(worst) : nlohmann::json(nullptr)}};
    }
    c.metrics["seconds"] = std::chrono::duration<double>(clock::now() - t0).count();
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
