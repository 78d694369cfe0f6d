// Stage `qa_images`: the pictures of a reconstruction for the report — skin (translucent) over skeleton
// from dorsal and lateral views, the HU histogram with the window and thresholds, and one windowed slice
// with the skin and bone outlines. Without a display the run still finishes: the data outputs are
// written and the report says which pictures are missing and why.
#include <fmt/format.h>

#include "core/atomic_file.h"
#include "pipeline/stages/stages.h"
#include "qa/headless_display.h"
#include "qa/histogram_plot.h"
#include "qa/mesh_render.h"
#include "qa/run_report.h"
#include "qa/slice_overlay.h"
#include "volume/crop.h"
#include "volume/hu_statistics.h"
#include "volume/window.h"

namespace ivorybill::pipeline::stages {
namespace {

// The mask's outline on axial slice k of the full volume (masks are kept cropped to their box).
std::vector<std::uint8_t> axial_mask_slice(const LabelMap& mask, const ImageGeometry& full, std::int64_t k) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(full.dims[0] * full.dims[1]), 0);
  const volume::IndexBox box = volume::box_in(full, mask.geometry);
  if (k < box.lo[2] || k >= box.hi[2]) return out;
  const std::vector<std::uint8_t> part = volume::extract_label_slice(mask, volume::SliceAxis::axial, k - box.lo[2]);
  const std::int64_t w = mask.geometry.dims[0], h = mask.geometry.dims[1];
  for (std::int64_t y = 0; y < h; ++y)
    std::copy_n(part.begin() + y * w, w, out.begin() + (box.lo[1] + y) * full.dims[0] + box.lo[0]);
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

StageDefinition qa_images_stage() {
  StageDefinition s;
  s.name = "qa_images";
  s.summary = "renders (dorsal, lateral), HU histogram with window and thresholds, a slice with outlines";
  s.consumes = {"volume", "hu_statistics", "thresholds", "skin_mask", "bone_mask", "skin_mesh", "skeleton_mesh"};
  s.produces = {"report_images"};
  s.options = {
      boolean_option("enabled", true, "make the pictures (false: the report has numbers only)"),
      integer_option("width_px", 800, 64, 4096, "px", "render width"),
      integer_option("height_px", 600, 64, 4096, "px", "render height"),
  };
  s.estimate = [](EstimateContext&) { return MemoryEstimate{400ull << 20, 0}; };
  s.run = [](StageContext& c) {
    std::vector<qa::ReportImage> images;
    if (!c.options.boolean("enabled")) {
      c.artifacts.put("report_images", images);
      return;
    }
    const Volume& hu = c.artifacts.get<Volume>("volume");
    const auto& t = c.artifacts.get<Thresholds>("thresholds");
    const auto& stats = c.artifacts.get<volume::HuStatistics>("hu_statistics");
    auto add = [&](const std::string& file, const std::string& caption) {
      c.run_dir.record_output("report/" + file);
      images.push_back({file, caption, "", false});
    };

    // Histogram: needs no display.
    qa::HistogramMarks marks;
    marks.window = qa::HuWindow{t.window_level_hu, t.window_width_hu};
    marks.thresholds = {{t.air_tissue_hu, "skin", qa::kSkinColour}, {t.tissue_bone_hu, "bone", qa::kBoneColour * 0.7}};
    qa::write_histogram_png({stats.histogram_first_hu, stats.bin_width_hu, stats.histogram}, marks,
                            c.run_dir.output_path("report/histogram.png"), {});
    add("histogram.png", fmt::format("HU histogram, window {:.0f}/{:.0f} HU, thresholds skin {:.0f} HU and bone {:.0f} HU",
                                     t.window_level_hu, t.window_width_hu, t.air_tissue_hu, t.tissue_bone_hu));

    // One axial slice through the middle of the specimen, with both outlines.
    const LabelMap& skin_mask = c.artifacts.get<LabelMap>("skin_mask");
    const LabelMap& bone_mask = c.artifacts.get<LabelMap>("bone_mask");
    const volume::IndexBox box = volume::box_in(hu.geometry, skin_mask.geometry);
    const std::int64_t k = (box.lo[2] + box.hi[2]) / 2;
    volume::Slice8 w = volume::window_slice(hu, volume::SliceAxis::axial, k, {t.window_level_hu, t.window_width_hu});
    qa::GraySlice g{w.width, w.height, w.spacing_x_mm, w.spacing_y_mm, std::move(w.pixels)};
    const std::string slice_file = fmt::format("slice_axial_{:03d}.png", k);
    qa::write_slice_overlay_png(g,
                                {{axial_mask_slice(skin_mask, hu.geometry, k), qa::kSkinColour, "skin"},
                                 {axial_mask_slice(bone_mask, hu.geometry, k), qa::kBoneColour * 0.7, "bone"}},
                                c.run_dir.output_path("report/" + slice_file),
                                fmt::format("axial slice {} (window {:.0f}/{:.0f} HU)", k, t.window_level_hu, t.window_width_hu));
    add(slice_file, fmt::format("axial slice {} with the skin and bone mask outlines", k));

    // Renders need a display; without one the run goes on and the report says what is missing.
    const TriMesh& skin = c.artifacts.get<TriMesh>("skin_mesh");
    const TriMesh& skeleton = c.artifacts.get<TriMesh>("skeleton_mesh");
    std::vector<qa::MeshLayer> layers = {{&skeleton, qa::kBoneColour, 1.0, "skeleton"},
                                         {&skin, qa::kSkinColour, qa::kSkinOpacity, "skin"}};
    for (auto [view, file] : {std::pair{qa::View::dorsal, "view_dorsal.png"}, {qa::View::left_lateral, "view_lateral_left.png"}}) {
      qa::RenderOptions r;
      r.width = static_cast<int>(c.options.integer("width_px"));
      r.height = static_cast<int>(c.options.integer("height_px"));
      r.view = view;
      specimen_axes(c, r);
      const std::string caption = fmt::format("{} view: skin (translucent) over skeleton", qa::view_name(view));
      try {
        qa::render_meshes_png(layers, r, c.run_dir.output_path(std::string("report/") + file));
        add(file, caption);
      } catch (const qa::DisplayUnavailableError& e) {
        images.push_back({file, caption, e.what(), true});
        c.warnings.push_back(e.what());
      }
    }
    c.metrics["images"] = images.size();
    c.artifacts.put("report_images", images);
  };
  return s;
}

}  // namespace ivorybill::pipeline::stages
