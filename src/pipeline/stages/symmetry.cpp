// Stage `symmetry`: the bilateral (midsagittal) plane of the specimen from the skin and skeleton meshes,
// the residuals of the fit and how asymmetric each mesh is about it -> symmetry.json, artifact
// "symmetry_plane" (ivorybill::Plane, mm LPS). Optionally one side is replaced by the mirror image of the
// other (the real left wing held lead and damage): skin_mirrored.vtp, skeleton_mirrored.vtp, and the
// mirrored meshes replace the "skin_mesh" and "skeleton_mesh" artifacts for the stages after this one.
//
// Sides: the plane's normal points toward +x of LPS, the specimen's left (surface/symmetry_plane.h), so
// the positive side is the left half: left_from_right keeps the negative (right) half and mirrors it.
#include <chrono>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/plane.h"
#include "io/mesh_writer.h"
#include "pipeline/stages/stages.h"
#include "surface/mesh_metrics.h"
#include "surface/mirror_mesh.h"
#include "surface/surface_distance.h"
#include "surface/symmetry_plane.h"

namespace ivorybill::pipeline::stages {
namespace {

glm::dvec3 vec3_from(const nlohmann::json& j) { return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()}; }

// The phantom's true midsagittal plane: the body frame's y = 0 plane, whose LPS normal is the truth's
// axes.left; the midline joints (root, spine, head) lie on it. Empty optional when the truth lacks them.
std::optional<Plane> truth_plane(const nlohmann::json& truth) {
  if (!truth.contains("axes") || !truth.contains("joints")) return std::nullopt;
  for (const auto& j : truth.at("joints"))
    if (j.value("name", "") == "root")
      return Plane{glm::normalize(vec3_from(truth.at("axes").at("left"))), vec3_from(j.at("centre_mm"))};
  return std::nullopt;
}

}  // namespace

StageDefinition symmetry_stage() {
  StageDefinition s;
  s.name = "symmetry";
  s.summary = "bilateral symmetry plane (PCA start, robust Ceres ICP), asymmetry; optionally mirror one side -> symmetry.json";
  s.consumes = {"volume", "skin_mesh", "skeleton_mesh"};
  s.produces = {"symmetry_plane", "skin_mesh", "skeleton_mesh"};  // the meshes are replaced only when mirroring
  s.options = {
      choice_option("meshes", "both", {"both", "skin", "skeleton"}, "which meshes the plane is fitted to"),
      integer_option("iterations", 40, 1, 1000, "", "ICP rounds at most (closest points found again each round)"),
      number_option("robust_loss_scale_mm", 1.0, 0.01, 100.0, "mm", "Cauchy loss scale: larger residuals (asymmetric parts) barely pull"),
      integer_option("max_points", 20000, 100, 1e7, "", "sample vertices in the fit"),
      number_option("max_median_residual_fraction", 0.005, 1e-5, 0.5, "",
                    "no detectable symmetry when the median residual exceeds this fraction of the bounding-box diagonal"),
      boolean_option("asymmetry", true, "distance of each mesh's vertices to its mirror image"),
      choice_option("mirror", "none", {"none", "left_from_right", "right_from_left"},
                    "replace one side by the mirror image of the other (writes *_mirrored.vtp)"),
      boolean_option("compare_with_truth", true, "angle and offset to the phantom's true midsagittal plane when known"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{128ull << 20, 64ull << 20}; };
  s.run = [](StageContext& c) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    const Volume& hu = c.artifacts.get<Volume>("volume");
    const TriMesh& skin = c.artifacts.get<TriMesh>("skin_mesh");
    const TriMesh& skeleton = c.artifacts.get<TriMesh>("skeleton_mesh");
    const std::string which = c.options.text("meshes");
    std::vector<const TriMesh*> meshes;
    std::vector<std::string> names;
    if (which != "skeleton") meshes.push_back(&skin), names.push_back("skin");
    if (which != "skin") meshes.push_back(&skeleton), names.push_back("skeleton");

    surface::SymmetryPlaneOptions o;
    o.max_iterations = static_cast<int>(c.options.integer("iterations"));
    o.robust_loss_scale_mm = c.options.number("robust_loss_scale_mm");
    o.max_points = static_cast<int>(c.options.integer("max_points"));
    o.max_median_residual_fraction = c.options.number("max_median_residual_fraction");
    o.compute_asymmetry = c.options.boolean("asymmetry");
    o.voxel_size_mm = surface::distance_voxel_size_mm(hu.geometry);
    const auto fit = surface::fit_symmetry_plane(meshes, o, sub_progress(c.progress, 0.0, 0.8));

    nlohmann::json doc = fit.to_json();
    doc["format"] = "ivorybill.symmetry";
    doc["version"] = 1;
    doc["meshes"] = names;
    doc["voxel_size_mm"] = o.voxel_size_mm;
    nlohmann::json asym = nlohmann::json::object();
    for (std::size_t k = 0; k < fit.asymmetry.size(); ++k) asym[names[k]] = fit.asymmetry[k].to_json();
    doc["asymmetry"] = asym;
    doc["truth"] = nullptr;
    if (!c.truth.empty() && c.options.boolean("compare_with_truth")) {
      if (const auto tp = truth_plane(nlohmann::json::parse(read_file(c.truth)))) {
        const double angle = surface::plane_angle_deg(*tp, fit.plane), offset = surface::plane_offset_mm(*tp, fit.plane);
        doc["truth"] = {{"file", c.truth.string()},
                        {"normal", {tp->normal.x, tp->normal.y, tp->normal.z}},
                        {"point_mm", {tp->point.x, tp->point.y, tp->point.z}},
                        {"angle_deg", angle},
                        {"offset_mm", offset},
                        {"offset_voxels", offset / o.voxel_size_mm}};
      }
    }

    const std::string mirror = c.options.text("mirror");
    doc["mirror"] = mirror;
    if (mirror != "none") {
      const auto keep = mirror == "left_from_right" ? surface::KeepSide::negative : surface::KeepSide::positive;
      const std::vector<std::pair<std::string, std::string>> metadata = {
          {"units", "mm"}, {"frame", "LPS"}, {"mirror", mirror}, {"source", c.input.string()}};
      nlohmann::json mirrored = nlohmann::json::object();
      for (const auto& [name, artifact] : {std::pair<std::string, std::string>{"skin", "skin_mesh"}, {"skeleton", "skeleton_mesh"}}) {
        TriMesh m = surface::mirror_half(c.artifacts.get<TriMesh>(artifact), fit.plane, keep);
        const auto mm = surface::compute_mesh_metrics(m);
        if (!mm.closed || !mm.edge_manifold)
          c.warnings.push_back(fmt::format("symmetry: the mirrored {} mesh is not closed and manifold ({} boundary edges, "
                                           "{} non-manifold edges); was the input closed?",
                                           name, mm.boundary_edges, mm.non_manifold_edges));
        mirrored[name] = mm.to_json();
        const std::string file = name + "_mirrored.vtp";
        io::write_mesh(c.run_dir.output_path(file), m, io::MeshFormat::vtp, metadata);
        c.run_dir.record_output(file);
        c.artifacts.put(artifact, std::move(m));
      }
      doc["mirrored"] = mirrored;
    }
    write_file_atomic(c.run_dir.output_path("symmetry.json"), doc.dump(2) + "\n");
    c.run_dir.record_output("symmetry.json");

    c.metrics["plane"] = doc["plane"];
    c.metrics["rms_residual_mm"] = fit.rms_residual_mm;
    c.metrics["median_abs_residual_mm"] = fit.median_abs_residual_mm;
    c.metrics["robust_rms_residual_mm"] = fit.robust_rms_residual_mm;
    c.metrics["inlier_fraction"] = fit.inlier_fraction;
    c.metrics["iterations"] = fit.iterations;
    c.metrics["asymmetry"] = asym;
    c.metrics["truth"] = doc["truth"];
    c.metrics["mirror"] = mirror;
    if (doc.contains("mirrored")) c.metrics["mirrored"] = doc["mirrored"];
    c.metrics["seconds"] = std::chrono::duration<double>(clock::now() - t0).count();
    c.artifacts.put("symmetry_plane", fit.plane);
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
