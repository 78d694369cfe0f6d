// Notebook 01 — reconstruction: from a CT volume to skin and skeleton surfaces, measured against truth.
//
// Input:  data_samples/phantom_sample/tucked/ct.nrrd (the bundled phantom scan) and its truth.json.
// Output: printed numbers — thresholds, mask volumes, triangle counts, surface error against the truth.
//
// The same steps as pipelines/reconstruct.yaml, written out as library calls so each can be read (and
// changed) on its own. Run: build/notebooks/notebook_01_reconstruct <repository root>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "io/volume_reader.h"
#include "phantom/phantom.h"
#include "surface/decimation.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface/smoothing.h"
#include "surface/surface_distance.h"
#include "volume/connected_components.h"
#include "volume/crop.h"
#include "volume/fill_holes.h"
#include "volume/hu_statistics.h"
#include "volume/surface_field.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

using namespace ivorybill;

// One surface: threshold -> mask decisions -> sub-voxel isosurface of the edited HU field -> smooth -> decimate.
static TriMesh reconstruct(const Volume& hu, double threshold_hu, bool fill_cavities, double min_island_mm3) {
  LabelMap mask = volume::threshold_mask(hu, threshold_hu);
  if (fill_cavities) volume::fill_holes(mask);                 // e.g. the air inside the humerus
  volume::remove_small_components(mask, min_island_mm3);       // specks go, every real piece stays
  const volume::IndexBox box = *volume::nonzero_bounds(mask, 2);  // work on the specimen's box only
  Volume field = volume::surface_field(volume::crop(hu, box), volume::crop(mask, box), threshold_hu,
                                       threshold_hu + 500, threshold_hu - 500);
  surface::IsosurfaceOptions iso;
  iso.isovalue_hu = threshold_hu;  // the isovalue of the blurred edge: the surface sits between voxels
  TriMesh mesh = surface::extract_isosurface(field, iso);
  mesh = surface::smooth_mesh(mesh, {});       // windowed sinc, volume kept
  surface::DecimationOptions d;
  d.reduction = 0.9;                           // keep 10% of the triangles
  return surface::decimate_mesh(mesh, d);
}

int main(int argc, char** argv) {
  const std::filesystem::path root = argc > 1 ? argv[1] : ".";
  const auto sample = root / "data_samples/phantom_sample/tucked";

  // 1. Read the CT in Hounsfield units (mm, LPS).
  Volume hu = io::read_volume(sample / "ct.nrrd").volume;
  const auto& g = hu.geometry;
  std::printf("CT: %lld x %lld x %lld voxels, %.3g x %.3g x %.3g mm\n", (long long)g.dims[0], (long long)g.dims[1],
              (long long)g.dims[2], g.spacing.x, g.spacing.y, g.spacing.z);

  // 2. Look at the histogram and let it suggest the two thresholds.
  volume::HuStatistics stats = volume::compute_hu_statistics(hu);
  volume::ThresholdSuggestion t = volume::suggest_thresholds(hu);
  std::printf("HU %d ... %d; air/tissue threshold %.0f HU, tissue/bone %.0f HU (%s)\n", stats.min_hu, stats.max_hu,
              t.air_tissue_hu, t.tissue_bone_hu, t.method.c_str());

  // 3. Skin (cavities filled) and skeleton (every bone kept) surfaces.
  TriMesh skin = reconstruct(hu, t.air_tissue_hu, true, 50.0);
  TriMesh skeleton = reconstruct(hu, t.tissue_bone_hu, false, 5.0);
  surface::MeshMetrics ms = surface::compute_mesh_metrics(skin), mb = surface::compute_mesh_metrics(skeleton);
  std::printf("skin: %zu triangles, %.0f mm3, closed %s; skeleton: %zu triangles, %.0f mm3, %lld pieces\n",
              skin.triangle_count(), ms.enclosed_volume_mm3, ms.closed ? "yes" : "no", skeleton.triangle_count(),
              mb.enclosed_volume_mm3, (long long)mb.components);

  // 4. Measure against the phantom's truth: distance to the exact skin surface, volume errors.
  const auto truth_json = nlohmann::json::parse(read_file(sample / "truth.json"));
  const auto truth = phantom::SpecimenTruth::from_json(truth_json);
  const double voxel = std::cbrt(g.spacing.x * g.spacing.y * g.spacing.z);
  auto d = surface::distance_to_sdf(skin, [&](const glm::dvec3& p) { return truth.skin_signed_distance(p); }, voxel, 3);
  const double true_skin = truth_json["volumes"]["skin_enclosed_mm3"];
  const double true_bone = truth_json["volumes"]["labels_mm3"]["bone"];
  std::printf("skin distance to truth: mean %.3f voxel, 95th percentile %.3f voxel; skin volume error %+.2f%%\n",
              d.mean_voxels, d.p95_voxels, 100 * (ms.enclosed_volume_mm3 - true_skin) / true_skin);
  std::printf("skeleton volume error %+.2f%%\n", 100 * (mb.enclosed_volume_mm3 - true_bone) / true_bone);

  // The notebook is also a test: it fails when the reconstruction is far off the truth.
  const bool ok = ms.closed && d.mean_voxels < 0.5 && std::abs(ms.enclosed_volume_mm3 - true_skin) < 0.02 * true_skin;
  std::printf("%s\n", ok ? "notebook 01: ok" : "notebook 01: reconstruction is off the truth");
  return ok ? 0 : 1;
}
