#include "rig/joint_truth_errors.h"

#include <algorithm>

namespace ivorybill::rig {
namespace {

nlohmann::json null_or(bool ok, double v) { return ok ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json error_entry(const CentreEstimate& e, const glm::dvec3& truth, double voxel_mm) {
  const double err = glm::length(e.centre - truth);
  const double sd = e.sd_mm();
  return {{"error_mm", err},
          {"error_voxels", err / voxel_mm},
          {"sd_mm", sd},
          {"error_over_sd", null_or(sd > 0.0, err / sd)}};
}

// How far the functional estimate is from the truth: its point, and across its line when it is one.
nlohmann::json functional_entry(const FunctionalEstimate& f, const glm::dvec3& truth, double voxel_mm) {
  nlohmann::json j = {{"point_error_mm", glm::length(f.estimate.centre - truth)}};
  if (f.line_direction) {
    const glm::dvec3 q = truth - f.estimate.centre;
    const double across = glm::length(q - glm::dot(q, *f.line_direction) * *f.line_direction);
    j["line_distance_mm"] = across;
    j["line_distance_voxels"] = across / voxel_mm;
    j["sd_across_mm"] = f.sd_across_mm;
    j["line_distance_over_sd"] = null_or(f.sd_across_mm > 0.0, across / f.sd_across_mm);
  }
  return j;
}

}  // namespace

std::map<std::string, glm::dvec3> truth_joint_centres(const nlohmann::json& truth) {
  std::map<std::string, glm::dvec3> out;
  if (!truth.contains("joints")) return out;
  for (const auto& j : truth.at("joints")) {
    if (!j.contains("name") || !j.contains("centre_mm")) continue;
    const auto& c = j.at("centre_mm");
    out[j.at("name").get<std::string>()] = {c.at(0).get<double>(), c.at(1).get<double>(), c.at(2).get<double>()};
  }
  return out;
}

nlohmann::json joint_errors_against_truth(const JointEstimation& estimation,
                                          const std::map<std::string, glm::dvec3>& truth, double voxel_mm) {
  nlohmann::json errors = nlohmann::json::object();
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (const JointRecord& r : estimation.joints) {
    const auto it = truth.find(r.joint);
    if (it == truth.end()) continue;
    nlohmann::json j = nlohmann::json::object();
    if (r.combined.identifiable) {
      j = error_entry(r.combined, it->second, voxel_mm);  // the reported centre
      const double e = j["error_mm"].get<double>();
      sum += e, worst = std::max(worst, e), ++n;
    }
    if (r.geometric.identifiable) j["geometric"] = error_entry(r.geometric, it->second, voxel_mm);
    if (r.functional && r.functional->ran) j["functional"] = functional_entry(*r.functional, it->second, voxel_mm);
    if (r.combined.identifiable && r.functional) j["combined"] = error_entry(r.combined, it->second, voxel_mm);
    if (!j.empty()) errors[r.joint] = j;
  }
  nlohmann::json lengths = nlohmann::json::object();
  for (const BoneLength& b : estimation.bone_lengths()) {
    if (!truth.count(b.from) || !truth.count(b.to)) continue;
    const double t = glm::length(truth.at(b.to) - truth.at(b.from));
    lengths[b.bone] = {{"length_mm", b.length_mm}, {"truth_mm", t}, {"error_percent", 100.0 * (b.length_mm - t) / t}};
  }
  const bool root = estimation.root && truth.count("root");
  return {{"voxel_size_mm", voxel_mm},
          {"joints", errors},
          {"bone_lengths", lengths},
          {"compared", n},
          {"mean_error_mm", null_or(n > 0, n ? sum / n : 0.0)},
          {"max_error_mm", null_or(n > 0, worst)},
          {"root_offset_mm", null_or(root, root ? glm::length(*estimation.root - truth.at("root")) : 0.0)}};
}

}  // namespace ivorybill::rig
