// Stage `surface_metrics`: topology and geometry of the skin and skeleton meshes and, when a ground truth
// is known (a phantom's truth.json), their distance to the true surfaces, the volume errors and which
// bones the skeleton surface found.
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "phantom/phantom.h"
#include "pipeline/stages/stages.h"
#include "surface/mesh_metrics.h"
#include "surface/surface_distance.h"

namespace ivorybill::pipeline::stages {
namespace {

double percent_error(double measured, double truth) { return 100.0 * (measured - truth) / truth; }

// Vertices of the skeleton mesh within `radius_mm` of each bone's outer surface: a bone is found when
// its surface carries mesh vertices.
nlohmann::json bones_found(const TriMesh& skeleton, const phantom::SpecimenTruth& truth, double radius_mm) {
  const auto& parts = truth.parts().parts();
  std::vector<std::atomic<int>> near(truth.max_bone_id() + 1);
  tbb::parallel_for(std::size_t{0}, skeleton.vertices.size(), [&](std::size_t v) {
    const glm::dvec3& p = skeleton.vertices[v];
    for (const auto& part : parts) {
      if (part.role != phantom::PartRole::bone) continue;
      if (std::abs(part.distance(p)) <= radius_mm) near[part.bone_id]++;
    }
  });
  nlohmann::json missing = nlohmann::json::array(), per_bone = nlohmann::json::object();
  int found = 0;
  for (const auto& b : truth.bones()) {
    int n = near[b.id].load();
    per_bone[b.name] = n;
    if (n > 0)
      ++found;
    else
      missing.push_back(b.name);
  }
  return {{"bones", truth.bones().size()}, {"found", found}, {"missing", missing}, {"vertices_near_bone", per_bone},
          {"radius_mm", radius_mm}};
}

}  // namespace

StageDefinition surface_metrics_stage() {
  StageDefinition s;
  s.name = "surface_metrics";
  s.summary = "mesh topology, area and volume; with a truth: distance to the true surfaces and volume errors";
  s.consumes = {"volume", "skin_mesh", "skeleton_mesh"};
  s.options = {
      boolean_option("compare_with_truth", true, "measure against the ground truth when there is one"),
      integer_option("samples_per_triangle", 3, 0, 100, "", "surface samples per triangle besides its vertices"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{64ull << 20, 0}; };
  s.run = [](StageContext& c) {
    const Volume& hu = c.artifacts.get<Volume>("volume");
    const TriMesh& skin = c.artifacts.get<TriMesh>("skin_mesh");
    const TriMesh& skeleton = c.artifacts.get<TriMesh>("skeleton_mesh");
    c.metrics["skin"] = surface::compute_mesh_metrics(skin).to_json();
    c.metrics["skeleton"] = surface::compute_mesh_metrics(skeleton).to_json();
    if (c.truth.empty() || !c.options.boolean("compare_with_truth")) {
      c.metrics["truth"] = nullptr;
      return;
    }
    const auto truth_json = nlohmann::json::parse(read_file(c.truth));
    const auto truth = phantom::SpecimenTruth::from_json(truth_json);
    // "Voxel" in the distance figures is the geometric mean of the three spacings.
    const glm::dvec3 sp = hu.geometry.spacing;
    const double voxel_mm = std::cbrt(sp.x * sp.y * sp.z);
    const int samples = static_cast<int>(c.options.integer("samples_per_triangle"));
    auto skin_d = surface::distance_to_sdf(
        skin, [&](const glm::dvec3& p) { return truth.skin_signed_distance(p); }, voxel_mm, samples);
    auto bone_d = surface::distance_to_sdf(
        skeleton, [&](const glm::dvec3& p) { return truth.bone_signed_distance(p); }, voxel_mm, samples);
    const auto& volumes = truth_json.at("volumes");
    const double true_skin = volumes.at("skin_enclosed_mm3").get<double>();
    const double true_bone = volumes.at("labels_mm3").at("bone").get<double>();
    nlohmann::json t;
    t["file"] = c.truth.string();
    t["voxel_mm"] = voxel_mm;
    t["skin"] = {{"distance", skin_d.to_json()},
                 {"true_volume_mm3", true_skin},
                 {"volume_error_percent", percent_error(c.metrics["skin"]["enclosed_volume_mm3"].get<double>(), true_skin)}};
    t["skeleton"] = {{"distance", bone_d.to_json()},
                     {"true_volume_mm3", true_bone},
                     {"volume_error_percent",
                      percent_error(c.metrics["skeleton"]["enclosed_volume_mm3"].get<double>(), true_bone)},
                     {"bones_found", bones_found(skeleton, truth, voxel_mm)}};
    c.metrics["truth"] = t;
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
