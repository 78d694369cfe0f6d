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
#include "volume/bone_cavity_fill.h"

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
  return {{"bones", truth.bones().size()},
          {"found", found},
          {"missing", missing},
          {"vertices_near_bone", per_bone},
          {"radius_mm", radius_mm}};
}

// The skeleton against the truth. A solid skeleton (the bone mask holds filled interior voxels) is the bones'
// envelope: its surface is compared with the outer bone surfaces and its volume with bone_enclosed_mm3. A shell
// skeleton is the bone material: compared with the material surface and labels_mm3.bone. Both volumes are
// reported either way, with the mask's material (its kBoneMaterial and kBoneWall voxels) against the true material and
// the cavity (envelope minus material) against the true cavity.
nlohmann::json skeleton_against_truth(const TriMesh& skeleton, double mesh_volume_mm3, const LabelMap& bone_mask,
                                      const phantom::SpecimenTruth& truth, const nlohmann::json& volumes,
                                      double voxel_mm, int samples) {
  std::int64_t material_voxels = 0, interior_voxels = 0;
  for (const std::uint8_t v : bone_mask.voxels) {
    material_voxels += v == volume::kBoneMaterial || v == volume::kBoneWall;
    interior_voxels += v == volume::kBoneInterior;
  }
  const bool solid = interior_voxels > 0;
  const double voxel_mm3 = bone_mask.geometry.voxel_volume_mm3();
  const double true_envelope = volumes.at("bone_enclosed_mm3").get<double>();
  const double true_material = volumes.at("labels_mm3").at("bone").get<double>();
  const double mask_material = static_cast<double>(material_voxels) * voxel_mm3;
  const double mask_envelope = static_cast<double>(material_voxels + interior_voxels) * voxel_mm3;
  const auto distance = surface::distance_to_sdf(
      skeleton,
      [&](const glm::dvec3& p) {
        return solid ? truth.bone_envelope_signed_distance(p) : truth.bone_signed_distance(p);
      },
      voxel_mm, samples);
  const double true_reference = solid ? true_envelope : true_material;
  // The surface's envelope: the mesh for a solid skeleton; for shells only the mask knows it (as far as it is
  // filled: not at all).
  const double envelope = solid ? mesh_volume_mm3 : mask_envelope;
  const double material = solid ? mask_material : mesh_volume_mm3;
  nlohmann::json j;
  j["compared_with"] = solid ? "envelope" : "material";
  j["distance"] = distance.to_json();
  j["true_volume_mm3"] = true_reference;
  j["volume_error_percent"] = percent_error(mesh_volume_mm3, true_reference);
  j["envelope"] = {{"measured_mm3", envelope},
                   {"true_mm3", true_envelope},
                   {"error_percent", percent_error(envelope, true_envelope)},
                   {"mask_mm3", mask_envelope},
                   {"mask_error_percent", percent_error(mask_envelope, true_envelope)}};
  j["material"] = {{"measured_mm3", material},
                   {"true_mm3", true_material},
                   {"error_percent", percent_error(material, true_material)},
                   {"mask_mm3", mask_material},
                   {"mask_error_percent", percent_error(mask_material, true_material)}};
  const double true_cavity = true_envelope - true_material;
  j["cavity"] = {{"measured_mm3", envelope - material},
                 {"true_mm3", true_cavity},
                 {"error_percent", true_cavity > 0 ? nlohmann::json(percent_error(envelope - material, true_cavity))
                                                   : nlohmann::json(nullptr)}};
  if (volumes.contains("pneumatic_cavity_mm3")) j["cavity"]["true_air_mm3"] = volumes["pneumatic_cavity_mm3"];
  return j;
}

}  // namespace

StageDefinition surface_metrics_stage() {
  StageDefinition s;
  s.name = "surface_metrics";
  s.summary = "mesh topology, area and volume; with a truth: distance to the true surfaces and volume errors";
  // The bone mask tells whether the skeleton is solid (bone_mask.solid: interior voxels) and holds its material.
  s.consumes = {"volume", "skin_mesh", "skeleton_mesh", "bone_mask"};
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
    const auto& volumes = truth_json.at("volumes");
    const double true_skin = volumes.at("skin_enclosed_mm3").get<double>();
    nlohmann::json t;
    t["file"] = c.truth.string();
    t["voxel_mm"] = voxel_mm;
    t["skin"] = {
        {"distance", skin_d.to_json()},
        {"true_volume_mm3", true_skin},
        {"volume_error_percent", percent_error(c.metrics["skin"]["enclosed_volume_mm3"].get<double>(), true_skin)}};
    t["skeleton"] = skeleton_against_truth(skeleton, c.metrics["skeleton"]["enclosed_volume_mm3"].get<double>(),
                                           c.artifacts.get<LabelMap>("bone_mask"), truth, volumes, voxel_mm, samples);
    t["skeleton"]["bones_found"] = bones_found(skeleton, truth, voxel_mm);
    c.metrics["truth"] = t;
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
