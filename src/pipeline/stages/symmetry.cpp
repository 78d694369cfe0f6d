// Stage `symmetry`: the bilateral (midsagittal) plane of the specimen from the skin and skeleton meshes,
// fitted to what is symmetric (surface/symmetry_plane.h: multi-start, trimmed robust Ceres ICP), whether it
// can be trusted, and where and how much the specimen is asymmetric about it -> symmetry.json, artifact
// "symmetry_plane" (ivorybill::Plane, mm LPS), report/symmetry_asymmetry.png (the first fitted mesh
// coloured by its distance to its mirror image, the plane's trace and the disagreeing regions numbered).
// Optionally one side is replaced by the mirror image of the other (the real left wing held lead and
// damage): skin_mirrored.vtp, skeleton_mirrored.vtp, and the mirrored meshes replace the "skin_mesh" and
// "skeleton_mesh" artifacts for the stages after this one.
//
// The run fails only when no plane can be found, or when mirroring is asked for and the plane is not
// trustworthy (docs/symmetry.md); an asymmetric specimen gives warnings and metrics.
//
// Sides: the plane's normal points toward +x of LPS, the specimen's left (surface/symmetry_plane.h), so
// the positive side is the left half: left_from_right keeps the negative (right) half and mirrors it.
#include <chrono>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/plane.h"
#include "io/mesh_writer.h"
#include "pipeline/stages/stages.h"
#include "qa/asymmetry_render.h"
#include "qa/headless_display.h"
#include "surface/mesh_metrics.h"
#include "surface/mirror_mesh.h"
#include "surface/surface_distance.h"
#include "surface/symmetry_plane.h"

namespace ivorybill::pipeline::stages {
namespace {

constexpr const char* kPicture = "symmetry_asymmetry.png";

glm::dvec3 vec3_from(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

// The phantom's true midsagittal plane: the body frame's y = 0 plane, whose LPS normal is the truth's
// axes.left; the midline joints (root, spine, head) lie on it. Empty optional when the truth lacks them.
std::optional<Plane> truth_plane(const nlohmann::json& truth) {
  if (!truth.contains("axes") || !truth.contains("joints")) return std::nullopt;
  for (const auto& j : truth.at("joints"))
    if (j.value("name", "") == "root")
      return Plane{glm::normalize(vec3_from(truth.at("axes").at("left"))), vec3_from(j.at("centre_mm"))};
  return std::nullopt;
}

std::string side_word(double side_mm) { return side_mm > 0.0 ? "left" : "right"; }

// "1) 5400 mm^2 on the left at (12, -3, 40) mm, up to 12.3 mm; 2) ..." for the largest regions.
std::string region_list(const surface::AsymmetrySummary& a, std::size_t count) {
  std::string out;
  for (std::size_t k = 0; k < std::min(count, a.regions.size()); ++k) {
    const auto& g = a.regions[k];
    out += fmt::format("{}{}) {:.0f} mm^2 on the {} at ({:.0f}, {:.0f}, {:.0f}) mm LPS, up to {:.3g} mm", k ? "; " : "",
                       k + 1, g.area_mm2, side_word(g.side_mm), g.centroid_mm.x, g.centroid_mm.y, g.centroid_mm.z,
                       g.max_mm);
  }
  return out;
}

// Specimen axes for the picture: the truth's when there is one, else the plane's normal as the left and
// the scanner convention (dorsal +y) made orthogonal to it.
void picture_axes(const StageContext& c, const Plane& plane, qa::RenderOptions& r) {
  if (!c.truth.empty()) {
    const auto truth = nlohmann::json::parse(read_file(c.truth));
    if (truth.contains("axes")) {
      const auto& axes = truth.at("axes");
      r.anterior = glm::normalize(vec3_from(axes.at("anterior")));
      r.left = glm::normalize(vec3_from(axes.at("left")));
      r.dorsal = glm::normalize(vec3_from(axes.at("dorsal")));
      return;
    }
  }
  r.left = plane.normal;
  glm::dvec3 dorsal = glm::dvec3(0, 1, 0) - plane.normal.y * plane.normal;
  if (glm::length(dorsal) < 0.1) dorsal = glm::dvec3(0, 0, 1) - plane.normal.z * plane.normal;
  r.dorsal = glm::normalize(dorsal);
  r.anterior = glm::cross(r.left, r.dorsal);
}

// report/symmetry_asymmetry.png; a missing display or an empty mesh is a warning, not a failure.
nlohmann::json render_picture(StageContext& c, const TriMesh& mesh, const std::string& name,
                              const surface::SymmetryPlaneResult& fit, std::size_t index) {
  nlohmann::json images = nlohmann::json::array();
  const surface::AsymmetrySummary& a = fit.asymmetry_regions[index];
  qa::AsymmetryRenderOptions o;
  o.render.view = qa::View::dorsal;
  picture_axes(c, fit.plane, o.render);
  o.render.margin = 0.12;
  o.threshold_mm = a.threshold_mm;
  o.render.title = fmt::format("dorsal view: {} coloured by its distance to its mirror image", name);
  o.legend = fmt::format("{:.1f} % of the surface beyond {:.3g} mm ({:.3g} voxels); plane inliers {:.1f} %, {}",
                         100.0 * a.area_fraction_beyond, a.threshold_mm, a.threshold_mm / a.voxel_size_mm,
                         100.0 * fit.inlier_fraction, fit.trust.trustworthy ? "trustworthy" : "not trustworthy");
  std::vector<qa::AsymmetryMark> marks;
  for (std::size_t k = 0; k < std::min<std::size_t>(5, a.regions.size()); ++k) {
    const auto& g = a.regions[k];
    marks.push_back({g.centroid_mm, fmt::format("{:.0f} mm^2 on the {}, up to {:.3g} mm", g.area_mm2,
                                                side_word(g.side_mm), g.max_mm)});
  }
  const std::string caption = fmt::format(
      "dorsal view: the {} coloured by the distance of each point to its mirror image across the symmetry plane "
      "(dashed); grey agrees within {:.3g} mm, the numbered regions disagree",
      name, a.threshold_mm);
  try {
    qa::render_asymmetry_png(mesh, fit.asymmetry[index].vertex_distance_mm, fit.plane, marks, o,
                             c.run_dir.output_path(std::string("report/") + kPicture));
    c.run_dir.record_output(std::string("report/") + kPicture);
    images.push_back({{"file", kPicture}, {"caption", caption}});
  } catch (const qa::DisplayUnavailableError& e) {
    c.warnings.push_back(fmt::format("{} not rendered: {}", kPicture, e.what()));
  } catch (const qa::NothingToRenderError& e) {
    c.warnings.push_back(fmt::format("{} not rendered: {}", kPicture, e.what()));
  }
  return images;
}

surface::SymmetryPlaneOptions fit_options(const StageContext& c, const Volume& hu) {
  surface::SymmetryPlaneOptions o;
  o.max_iterations = static_cast<int>(c.options.integer("iterations"));
  o.max_points = static_cast<int>(c.options.integer("max_points"));
  o.robust_loss_scale_voxels = c.options.number("robust_loss_scale_voxels");
  o.inlier_distance_voxels = c.options.number("inlier_distance_voxels");
  o.min_inlier_fraction = c.options.number("min_inlier_fraction");
  o.max_inlier_spread = c.options.number("max_inlier_spread");
  o.ambiguity_ratio = c.options.number("ambiguity_ratio");
  o.min_body_inlier_fraction = c.options.number("min_body_inlier_fraction");
  o.max_inlier_rms_voxels = c.options.number("max_inlier_rms_voxels");
  o.max_instability_deg = c.options.number("max_instability_deg");
  o.compute_asymmetry = c.options.boolean("asymmetry");
  o.regions.threshold_voxels = c.options.number("asymmetry_threshold_voxels");
  o.regions.min_area_voxels = c.options.number("asymmetry_min_region_voxels");
  o.voxel_size_mm = surface::distance_voxel_size_mm(hu.geometry);
  return o;
}

}  // namespace

StageDefinition symmetry_stage() {
  StageDefinition s;
  s.name = "symmetry";
  s.version = 2;  // 2: fitted to the symmetric part, trust, asymmetry regions, the picture
  s.summary =
      "bilateral symmetry plane fitted to the symmetric part (multi-start, trimmed robust Ceres ICP), its trust, the "
      "asymmetry and its regions; optionally mirror one side -> symmetry.json, report/symmetry_asymmetry.png";
  s.consumes = {"volume", "skin_mesh", "skeleton_mesh"};
  s.produces = {"symmetry_plane", "skin_mesh", "skeleton_mesh"};  // the meshes are replaced only when mirroring
  // Defaults are the library's (one place for them).
  const surface::SymmetryPlaneOptions d;
  s.options = {
      choice_option("meshes", "both", {"both", "skin", "skeleton"}, "which meshes the plane is fitted to"),
      integer_option("iterations", d.max_iterations, 1, 1000, "",
                     "ICP rounds at most (closest points found again each round)"),
      integer_option("max_points", d.max_points, 100, 1e7, "", "sample vertices in the fit"),
      number_option("robust_loss_scale_voxels", d.robust_loss_scale_voxels, 0.01, 100.0, "voxels",
                    "Cauchy loss scale of the inliers' residuals"),
      number_option(
          "inlier_distance_voxels", d.inlier_distance_voxels, 0.1, 100.0, "voxels",
          "a sample is symmetric when its mirror image lies this close to the surface (normals within 45 deg)"),
      number_option("min_inlier_fraction", d.min_inlier_fraction, 0.01, 1.0, "",
                    "no detectable symmetry (the run fails) when fewer samples than this are symmetric"),
      number_option(
          "max_inlier_spread", d.max_inlier_spread, 0.01, 1.0, "",
          "no detectable symmetry (the run fails) when the symmetric samples' RMS mirror distance exceeds this "
          "fraction of inlier_distance_voxels"),
      number_option(
          "ambiguity_ratio", d.ambiguity_ratio, 0.01, 1.0, "",
          "ambiguous (the run fails) when a second plane > 15 deg away has this fraction of the best's inliers"),
      number_option("min_body_inlier_fraction", d.min_body_inlier_fraction, 0.0, 1.0, "",
                    "trust: symmetric samples among the central half of the surface (body and head)"),
      number_option("max_inlier_rms_voxels", d.max_inlier_rms_voxels, 0.01, 100.0, "voxels",
                    "trust: RMS mirror distance of the inliers"),
      number_option("max_instability_deg", d.max_instability_deg, 0.001, 45.0, "deg",
                    "trust: largest turn of the plane when the fit is restarted 3 deg away"),
      boolean_option("asymmetry", d.compute_asymmetry,
                     "distance of each mesh's vertices to its mirror image, and its regions"),
      number_option("asymmetry_threshold_voxels", d.regions.threshold_voxels, 0.1, 100.0, "voxels",
                    "a vertex disagrees with its mirror image beyond this distance"),
      number_option("asymmetry_min_region_voxels", d.regions.min_area_voxels, 0.0, 1e9, "voxel faces",
                    "disagreeing regions smaller than this area are counted, not listed"),
      number_option("asymmetry_warning_fraction", 0.02, 0.0, 1.0, "",
                    "warn when more than this fraction of a mesh's area disagrees with its mirror image"),
      boolean_option("picture", true, "render report/symmetry_asymmetry.png (needs a display; a warning without)"),
      choice_option(
          "mirror", "none", {"none", "left_from_right", "right_from_left"},
          "replace one side by the mirror image of the other (writes *_mirrored.vtp; needs a trustworthy plane)"),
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

    const surface::SymmetryPlaneOptions o = fit_options(c, hu);
    const auto fit = surface::fit_symmetry_plane(meshes, o, sub_progress(c.progress, 0.0, 0.8));

    nlohmann::json doc = fit.to_json();
    doc["format"] = "ivorybill.symmetry";
    doc["version"] = 2;
    doc["meshes"] = names;
    nlohmann::json asym = nlohmann::json::object();
    for (std::size_t k = 0; k < fit.asymmetry.size(); ++k) {
      asym[names[k]] = fit.asymmetry[k].to_json();
      asym[names[k]]["regions"] = fit.asymmetry_regions[k].to_json();
    }
    doc["asymmetry"] = asym;
    doc["truth"] = nullptr;
    if (!c.truth.empty() && c.options.boolean("compare_with_truth")) {
      if (const auto tp = truth_plane(nlohmann::json::parse(read_file(c.truth)))) {
        const double angle = surface::plane_angle_deg(*tp, fit.plane),
                     offset = surface::plane_offset_mm(*tp, fit.plane);
        doc["truth"] = {{"file", c.truth.string()},
                        {"normal", {tp->normal.x, tp->normal.y, tp->normal.z}},
                        {"point_mm", {tp->point.x, tp->point.y, tp->point.z}},
                        {"angle_deg", angle},
                        {"offset_mm", offset},
                        {"offset_voxels", offset / o.voxel_size_mm}};
      }
    }

    // Asymmetry and trust: warnings, not failures, unless one side is to be rebuilt from the other.
    const double warn_fraction = c.options.number("asymmetry_warning_fraction");
    for (std::size_t k = 0; k < fit.asymmetry_regions.size(); ++k) {
      const auto& a = fit.asymmetry_regions[k];
      if (a.vertices > 0 && a.area_fraction_beyond > warn_fraction)
        c.warnings.push_back(fmt::format(
            "symmetry: the specimen is asymmetric: {:.1f} % of the {} lies more than {:.3g} mm ({:.3g} voxels) from "
            "its mirror image (warning above {:.1f} %); {} region(s), the largest: {}",
            100.0 * a.area_fraction_beyond, names[k], a.threshold_mm, a.threshold_mm / a.voxel_size_mm,
            100.0 * warn_fraction, a.region_count, region_list(a, 3)));
    }
    const std::string mirror = c.options.text("mirror");
    const std::string reasons = fmt::format("{}", fmt::join(fit.trust.reasons, "; "));
    if (!fit.trust.trustworthy && mirror != "none")
      throw SolverError(fmt::format(
          "symmetry: mirror: {} rebuilds one side from the other, but the plane is not trustworthy: {} (inliers {:.1f} "
          "% of the surface, body {:.1f} %, inlier RMS {:.3g} voxels, stability {:.3g} deg; docs/symmetry.md)",
          mirror, reasons, 100.0 * fit.inlier_fraction, 100.0 * fit.body_inlier_fraction,
          fit.inlier_rms_mm / fit.voxel_size_mm, fit.stability_deg));
    if (!fit.trust.trustworthy)
      c.warnings.push_back("symmetry: the plane is not trustworthy enough to mirror one side onto the other: " +
                           reasons);

    // The picture before mirroring: the mirrored meshes replace the artifacts the fit was made on.
    nlohmann::json images = nlohmann::json::array();
    if (c.options.boolean("picture") && !fit.asymmetry.empty())
      images = render_picture(c, *meshes.front(), names.front(), fit, 0);

    doc["mirror"] = mirror;
    if (mirror != "none") {
      const auto keep = mirror == "left_from_right" ? surface::KeepSide::negative : surface::KeepSide::positive;
      const std::vector<std::pair<std::string, std::string>> metadata = {
          {"units", "mm"}, {"frame", "LPS"}, {"mirror", mirror}, {"source", c.input.string()}};
      nlohmann::json mirrored = nlohmann::json::object();
      for (const auto& [name, artifact] :
           {std::pair<std::string, std::string>{"skin", "skin_mesh"}, {"skeleton", "skeleton_mesh"}}) {
        TriMesh m = surface::mirror_half(c.artifacts.get<TriMesh>(artifact), fit.plane, keep);
        const auto mm = surface::compute_mesh_metrics(m);
        if (!mm.closed || !mm.edge_manifold)
          c.warnings.push_back(
              fmt::format("symmetry: the mirrored {} mesh is not closed and manifold ({} boundary edges, "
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

    for (const char* key : {"plane", "voxel_size_mm", "rms_residual_mm", "median_abs_residual_mm", "inlier_fraction",
                            "support", "body_inlier_fraction", "inlier_rms_mm", "inlier_rms_voxels", "stability_deg",
                            "trust", "iterations", "start", "start_to_final_deg"})
      c.metrics[key] = doc[key];
    c.metrics["asymmetry"] = asym;
    c.metrics["truth"] = doc["truth"];
    c.metrics["mirror"] = mirror;
    if (doc.contains("mirrored")) c.metrics["mirrored"] = doc["mirrored"];
    c.metrics["images"] = images;
    c.metrics["seconds"] = std::chrono::duration<double>(clock::now() - t0).count();
    c.artifacts.put("symmetry_plane", fit.plane);
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
