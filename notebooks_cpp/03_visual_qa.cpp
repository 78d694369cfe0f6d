// Notebook 03 — visual QA: the pictures a researcher checks a reconstruction by (thesis figs. 4.4,
// 4.6–4.7, 4.11–4.13, 6.22), made headless.
//
// Input:  data_samples/phantom_sample/tucked (CT and truth).
// Output: PNGs in the folder given as second argument (default: notebook_03_out/): a dorsal render of skin
//         over skeleton, a windowed slice with the skin outline, the skin coloured by its distance to the
//         truth, and the yellow-scale difference between the skin at two thresholds.
// Run: build/notebooks/notebook_03_visual_qa <repository root> [output folder]
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "io/volume_reader.h"
#include "phantom/phantom.h"
#include "qa/distance_map.h"
#include "qa/image_difference.h"
#include "qa/mesh_render.h"
#include "qa/slice_overlay.h"
#include "surface/isosurface.h"
#include "volume/threshold_mask.h"
#include "volume/window.h"

using namespace ivorybill;

static TriMesh skin_at(const Volume& hu, double threshold_hu) {
  surface::IsosurfaceOptions iso;
  iso.isovalue_hu = threshold_hu;
  return surface::extract_isosurface(hu, iso);
}

int main(int argc, char** argv) {
  const std::filesystem::path root = argc > 1 ? argv[1] : ".";
  const std::filesystem::path out = argc > 2 ? argv[2] : "notebook_03_out";
  std::filesystem::create_directories(out);
  const auto sample = root / "data_samples/phantom_sample/tucked";
  const Volume hu = io::read_volume(sample / "ct.nrrd").volume;
  const auto truth = phantom::SpecimenTruth::from_json(nlohmann::json::parse(read_file(sample / "truth.json")));

  // 1. Skin over skeleton from above: the first look at any reconstruction.
  const TriMesh skin = skin_at(hu, -470), skeleton = skin_at(hu, 520);
  qa::RenderOptions dorsal;  // the phantom's axes: anterior +z, left +x, dorsal +y
  dorsal.view = qa::View::dorsal;
  qa::render_meshes_png({{&skeleton, qa::kBoneColour, 1.0, "skeleton"}, {&skin, qa::kSkinColour, qa::kSkinOpacity, "skin"}},
                        dorsal, out / "view_dorsal.png");

  // 2. A windowed slice with the skin mask's outline: does the threshold follow the edge?
  const std::int64_t k = hu.geometry.dims[2] / 2;
  volume::Slice8 w = volume::window_slice(hu, volume::SliceAxis::axial, k, {40, 1000});
  LabelMap mask = volume::threshold_mask(hu, -470);
  qa::write_slice_overlay_png({w.width, w.height, w.spacing_x_mm, w.spacing_y_mm, w.pixels},
                              {{volume::extract_label_slice(mask, volume::SliceAxis::axial, k), qa::kSkinColour, "skin"}},
                              out / "slice_axial.png", "axial slice, window 40/1000 HU");

  // 3. Where is the surface off? Colour it by its distance to the true skin.
  std::vector<double> distance(skin.vertices.size());
  for (std::size_t v = 0; v < distance.size(); ++v) distance[v] = std::abs(truth.skin_signed_distance(skin.vertices[v]));
  qa::DistanceMapOptions dm;
  dm.render = dorsal;
  dm.title = "skin: distance to the true surface";
  qa::render_distance_map_png(skin, distance, dm, out / "distance_skin_truth.png");

  // 4. What does a threshold change do? The yellow-scale difference of two renders (thesis fig. 6.22).
  const TriMesh skin_low = skin_at(hu, -700);
  qa::render_meshes_png({{&skin_low, qa::kSkinColour, 1.0, "skin at -700 HU"}}, dorsal, out / "skin_low.png");
  qa::render_meshes_png({{&skin, qa::kSkinColour, 1.0, "skin at -470 HU"}}, dorsal, out / "skin_mid.png");
  const qa::ImageDifference d = qa::write_difference_png(out / "skin_low.png", out / "skin_mid.png", out / "difference.png", 8);
  std::printf("pictures in %s; the two thresholds change %.2f%% of the pixels\n", out.string().c_str(),
              100 * d.fraction_differing);

  // The notebook is also a test: the pictures exist and the threshold change is visible but small.
  bool ok = d.fraction_differing > 0.001 && d.fraction_differing < 0.5;
  for (const char* f : {"view_dorsal.png", "slice_axial.png", "distance_skin_truth.png", "difference.png"})
    ok = ok && std::filesystem::file_size(out / f) > 1000;
  std::printf("%s\n", ok ? "notebook 03: ok" : "notebook 03: a picture is missing or the difference is implausible");
  return ok ? 0 : 1;
}
