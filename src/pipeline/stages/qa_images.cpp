// Stage `qa_images`: the pictures of a reconstruction for the report — skin (translucent) over skeleton
// from dorsal and lateral views, the HU histogram with the window and thresholds, and one windowed slice
// with the skin and bone outlines. Without a display the run still finishes: the data outputs are
// written and the report says which pictures are missing and why.
#include <tbb/parallel_for.h>

#include <algorithm>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/plane.h"
#include "io/mesh_writer.h"
#include "phantom/phantom.h"
#include "pipeline/stages/stages.h"
#include "qa/distance_map.h"
#include "qa/headless_display.h"
#include "qa/histogram_plot.h"
#include "qa/mesh_render.h"
#include "qa/run_report.h"
#include "qa/slice_overlay.h"
#include "surface/mesh_distance.h"
#include "surface/mirror_mesh.h"
#include "surface/surface_distance.h"
#include "volume/bone_cavity_fill.h"
#include "volume/crop.h"
#include "volume/hu_statistics.h"
#include "volume/window.h"

namespace ivorybill::pipeline::stages {
namespace {

// Outline colour of bone on slices and histograms: ivory (the render colour) vanishes on white bone, so
// outlines use a blue that stands apart from grey, white and the skin's pink.
constexpr glm::dvec3 kBoneOutline{0.20, 0.55, 1.00};
// The masks of what was taken out, when the pipeline made them: feathers (green, apart from the skin's
// pink and the bone's blue) and metal with its streaks (orange).
constexpr glm::dvec3 kFeatherOutline{0.25, 0.85, 0.30};
constexpr glm::dvec3 kMetalOutline{1.00, 0.55, 0.05};

// The mask on slice `index` along `axis` of the full volume, in window_slice's pixel layout (masks are kept
// cropped to their box, so the cropped slice is pasted at the box's place; rows of coronal and sagittal
// slices run from superior down, see volume/window.h).
std::vector<std::uint8_t> full_mask_slice(const LabelMap& mask, const ImageGeometry& full, volume::SliceAxis axis,
                                          std::int64_t index) {
  const volume::Slice8 layout = volume::slice_layout(full, axis);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(layout.width) * layout.height, 0);
  const volume::IndexBox box = volume::box_in(full, mask.geometry);
  const int fixed = axis == volume::SliceAxis::axial ? 2 : axis == volume::SliceAxis::coronal ? 1 : 0;
  if (index < box.lo[fixed] || index >= box.hi[fixed]) return out;
  const std::vector<std::uint8_t> part = volume::extract_label_slice(mask, axis, index - box.lo[fixed]);
  const volume::Slice8 part_layout = volume::slice_layout(mask.geometry, axis);
  const std::int64_t x0 = axis == volume::SliceAxis::sagittal ? box.lo[1] : box.lo[0];
  const std::int64_t y0 = axis == volume::SliceAxis::axial ? box.lo[1] : full.dims[2] - box.hi[2];
  for (std::int64_t y = 0; y < part_layout.height; ++y)
    std::copy_n(part.begin() + y * part_layout.width, part_layout.width, out.begin() + (y0 + y) * layout.width + x0);
  return out;
}

// Specimen axes from the truth when there is one (the phantom records them), else the phantom's
// convention (anterior +z, left +x, dorsal +y), which is also how a bird lies supine in a CT scanner.
void specimen_axes(const StageContext& c, qa::RenderOptions& r) {
  if (c.truth.empty()) return;
  const auto axes = nlohmann::json::parse(read_file(c.truth)).at("axes");
  auto vec = [&](const char* k) { return glm::dvec3(axes[k][0], axes[k][1], axes[k][2]); };
  r.anterior = vec("anterior");
  r.left = vec("left");
  r.dorsal = vec("dorsal");
}

}  // namespace

qa::HistogramMarks histogram_marks(const Thresholds& t) {
  qa::HistogramMarks marks;
  marks.window = qa::HuWindow{t.window_level_hu, t.window_width_hu};
  marks.thresholds = {{t.air_tissue_hu, "skin", qa::kSkinColour}, {t.tissue_bone_hu, "bone", kBoneOutline}};
  return marks;
}

StageDefinition qa_images_stage() {
  StageDefinition s;
  s.name = "qa_images";
  s.summary = "renders from six anatomical views, HU histogram with window and thresholds, slices with outlines";
  s.consumes = {"volume", "hu_statistics", "thresholds", "skin_mask", "bone_mask", "skin_mesh", "skeleton_mesh"};
  s.optional_consumes = {"feather_mask", "metal_mask", "symmetry_plane"};
  s.produces = {};
  s.options = {
      boolean_option("enabled", true, "make the pictures (false: the report has numbers only)"),
      integer_option("width_px", 800, 64, 4096, "px", "render width"),
      integer_option("height_px", 600, 64, 4096, "px", "render height"),
      boolean_option("all_views", true, "all six anatomical views (false: dorsal and left lateral only)"),
      integer_option("slices_per_axis", 3, 1, 20, "", "slice overlays along each of the three axes"),
      boolean_option("distance_maps", true,
                     "surfaces coloured by their distance to the truth (when there is one), to the reference run "
                     "and to their mirror image (after a symmetry stage)"),
      input_path_option("reference_run",
                        "an earlier run directory: skin and skeleton coloured by their signed "
                        "distance to its skin.vtp and skeleton.vtp"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{400ull << 20, 0}; };
  s.run = [](StageContext& c) {
    std::vector<qa::ReportImage> images;
    if (!c.options.boolean("enabled")) return;
    const Volume& hu = c.artifacts.get<Volume>("volume");
    const auto& t = c.artifacts.get<Thresholds>("thresholds");
    const auto& stats = c.artifacts.get<volume::HuStatistics>("hu_statistics");
    auto add = [&](const std::string& file, const std::string& caption) {
      c.run_dir.record_output("report/" + file);
      images.push_back({file, caption, "", false});
    };

    // Histogram: needs no display.
    qa::write_histogram_png({stats.histogram_first_hu, stats.bin_width_hu, stats.histogram}, histogram_marks(t),
                            c.run_dir.output_path("report/histogram.png"), {});
    add("histogram.png",
        fmt::format("HU histogram, window {:.0f}/{:.0f} HU, thresholds skin {:.0f} HU and bone {:.0f} HU",
                    t.window_level_hu, t.window_width_hu, t.air_tissue_hu, t.tissue_bone_hu));

    // Slices through the specimen along each axis, evenly spaced inside its box, with both outlines.
    const LabelMap& skin_mask = c.artifacts.get<LabelMap>("skin_mask");
    const LabelMap& bone_mask = c.artifacts.get<LabelMap>("bone_mask");
    const volume::IndexBox box = volume::box_in(hu.geometry, skin_mask.geometry);
    const int per_axis = static_cast<int>(c.options.integer("slices_per_axis"));
    std::vector<std::tuple<std::string, glm::dvec3, std::string>> optional_outlines;
    if (c.artifacts.has("feather_mask"))
      optional_outlines.emplace_back("feather_mask", kFeatherOutline, "feathers removed");
    if (c.artifacts.has("metal_mask")) optional_outlines.emplace_back("metal_mask", kMetalOutline, "metal");
    std::string outline_names = "skin";
    for (std::size_t i = 0; i < optional_outlines.size(); ++i)
      outline_names += ", " + std::get<2>(optional_outlines[i]);
    outline_names += " and bone";
    for (auto axis : {volume::SliceAxis::axial, volume::SliceAxis::coronal, volume::SliceAxis::sagittal}) {
      const int fixed = axis == volume::SliceAxis::axial ? 2 : axis == volume::SliceAxis::coronal ? 1 : 0;
      for (int n = 1; n <= per_axis; ++n) {
        const std::int64_t index = box.lo[fixed] + (box.hi[fixed] - box.lo[fixed]) * n / (per_axis + 1);
        volume::Slice8 w = volume::window_slice(hu, axis, index, {t.window_level_hu, t.window_width_hu});
        qa::GraySlice g{w.width, w.height, w.spacing_x_mm, w.spacing_y_mm, std::move(w.pixels)};
        const std::string name = volume::slice_axis_name(axis);
        const std::string file = fmt::format("slice_{}_{:03d}.png", name, index);
        std::vector<qa::MaskOverlay> outlines = {
            {full_mask_slice(skin_mask, hu.geometry, axis, index), qa::kSkinColour, "skin"},
            {full_mask_slice(bone_mask, hu.geometry, axis, index), kBoneOutline, "bone"}};
        for (const auto& [artifact, colour, label] : optional_outlines)
          outlines.push_back(
              {full_mask_slice(c.artifacts.get<LabelMap>(artifact), hu.geometry, axis, index), colour, label});
        qa::write_slice_overlay_png(
            g, outlines, c.run_dir.output_path("report/" + file),
            fmt::format("{} slice {} (window {:.0f}/{:.0f} HU)", name, index, t.window_level_hu, t.window_width_hu));
        add(file, fmt::format("{} slice {} with the {} outlines", name, index, outline_names));
      }
    }

    // Renders need a display; without one the run goes on and the report says what is missing.
    const TriMesh& skin = c.artifacts.get<TriMesh>("skin_mesh");
    const TriMesh& skeleton = c.artifacts.get<TriMesh>("skeleton_mesh");
    std::vector<qa::MeshLayer> layers = {{&skeleton, qa::kBoneColour, 1.0, "skeleton"},
                                         {&skin, qa::kSkinColour, qa::kSkinOpacity, "skin"}};
    std::vector<std::pair<qa::View, std::string>> views = {{qa::View::dorsal, "view_dorsal.png"},
                                                           {qa::View::left_lateral, "view_lateral_left.png"}};
    if (c.options.boolean("all_views"))
      views.insert(views.end(), {{qa::View::ventral, "view_ventral.png"},
                                 {qa::View::right_lateral, "view_lateral_right.png"},
                                 {qa::View::anterior, "view_anterior.png"},
                                 {qa::View::posterior, "view_posterior.png"}});
    for (const auto& [view, file] : views) {
      qa::RenderOptions r;
      r.width = static_cast<int>(c.options.integer("width_px"));
      r.height = static_cast<int>(c.options.integer("height_px"));
      r.view = view;
      specimen_axes(c, r);
      const std::string caption = fmt::format("{} view: skin (translucent) over skeleton", qa::view_name(view));
      try {
        qa::render_meshes_png(layers, r, c.run_dir.output_path("report/" + file));
        add(file, caption);
      } catch (const qa::DisplayUnavailableError& e) {
        images.push_back({file, caption, e.what(), true});
        if (c.warnings.empty() || c.warnings.back() != e.what()) c.warnings.push_back(e.what());
      }
    }
    // Distance maps, dorsal view: to the true surface, to an earlier run's surface and to the mirror image.
    auto distance_map = [&](const std::string& name, const TriMesh& mesh, const std::vector<double>& distance,
                            const std::string& against, const std::string& what) {
      const std::string file = "distance_" + name + "_" + against + ".png";
      qa::DistanceMapOptions o;
      o.render.width = static_cast<int>(c.options.integer("width_px"));
      o.render.height = static_cast<int>(c.options.integer("height_px"));
      o.render.view = qa::View::dorsal;
      specimen_axes(c, o.render);
      o.title = "distance of the " + name + " surface to " + what;
      const std::string caption = "dorsal view: " + name + " coloured by its distance to " + what + " (mm)";
      try {
        qa::render_distance_map_png(mesh, distance, o, c.run_dir.output_path("report/" + file));
        add(file, caption);
      } catch (const qa::DisplayUnavailableError& e) {
        images.push_back({file, caption, e.what(), true});
      }
    };
    const std::vector<std::pair<std::string, const TriMesh*>> surfaces = {{"skin", &skin}, {"skeleton", &skeleton}};
    if (c.options.boolean("distance_maps") && !c.truth.empty()) {
      const auto truth = phantom::SpecimenTruth::from_json(nlohmann::json::parse(read_file(c.truth)));
      for (const auto& [name, surface] : surfaces) {
        // A plain pointer, not the binding: clang 14 (the fuzz build) cannot capture a binding in a lambda.
        const TriMesh* mesh = surface;
        if (mesh->empty()) continue;
        std::vector<double> distance(mesh->vertices.size());
        const bool is_skin = name == "skin";
        // A solid skeleton (filled interior voxels in the bone mask) is the bones' envelope, shells their material.
        const bool solid_bones = std::find(bone_mask.voxels.begin(), bone_mask.voxels.end(), volume::kBoneInterior) !=
                                 bone_mask.voxels.end();
        tbb::parallel_for(std::size_t{0}, mesh->vertices.size(), [&](std::size_t v) {
          const glm::dvec3& p = mesh->vertices[v];
          distance[v] = std::abs(is_skin       ? truth.skin_signed_distance(p)
                                 : solid_bones ? truth.bone_envelope_signed_distance(p)
                                               : truth.bone_signed_distance(p));
        });
        distance_map(name, *mesh, distance, "truth", "the true surface");
      }
    }
    const std::string reference = c.options.text("reference_run");
    if (c.options.boolean("distance_maps") && !reference.empty()) {
      // Signed (outside the reference positive) when the reference surface is closed, else unsigned.
      for (const auto& [name, mesh] : surfaces) {
        const std::filesystem::path file = std::filesystem::path(reference) / (name + ".vtp");
        if (mesh->empty() || !std::filesystem::exists(file)) {
          c.warnings.push_back(
              fmt::format("qa_images: reference_run {} has no {}.vtp; no distance map to it", reference, name));
          continue;
        }
        const surface::MeshDistanceField field(io::read_mesh(file));
        surface::MeshDistanceOptions o;
        o.signed_distance = field.closed();
        o.voxel_size_mm = surface::distance_voxel_size_mm(hu.geometry);
        const surface::MeshDistanceResult r = surface::mesh_distance(*mesh, field, o, c.progress);
        c.metrics["distance_to_reference"][name] = r.to_json();
        distance_map(name, *mesh, r.vertex_distance_mm, "reference", "the reference run's (" + file.string() + ")");
      }
    }
    if (c.options.boolean("distance_maps") && c.artifacts.has("symmetry_plane")) {
      const auto& plane = c.artifacts.get<Plane>("symmetry_plane");
      for (const auto& [name, mesh] : surfaces) {
        if (mesh->empty()) continue;
        surface::MeshDistanceOptions o;
        o.voxel_size_mm = surface::distance_voxel_size_mm(hu.geometry);
        const surface::MeshDistanceResult r =
            surface::mesh_distance(*mesh, surface::reflect_mesh(*mesh, plane), o, c.progress);
        c.metrics["distance_to_mirror"][name] = r.to_json();
        distance_map(name, *mesh, r.vertex_distance_mm, "mirror", "its mirror image across the symmetry plane");
      }
    }
    // The renders lead the report: they are what a reader looks at first.
    std::stable_partition(images.begin(), images.end(), [](const qa::ReportImage& i) {
      return i.file.rfind("view_", 0) == 0 || i.file.rfind("distance_", 0) == 0;
    });
    c.metrics["images"] = images.size();
    // The list with captions, for the report (and for `ivorybill report` to rebuild it from the files).
    nlohmann::json list = nlohmann::json::array();
    for (const auto& i : images)
      list.push_back({{"file", i.file}, {"caption", i.caption}, {"missing", i.missing}, {"incomplete", i.incomplete}});
    c.run_dir.write_output("report/images.json", list.dump(2) + "\n");
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
