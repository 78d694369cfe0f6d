// Notebook 02 — from a feathered CT to an animation mesh: the hand work of thesis ch. 4 made automatic.
//
// Input:  the `sample` phantom with feathers, generated here (1.04 x 1.04 x 1.667 mm voxels), and its truth.
// Output: printed numbers — feathers removed against the truth, contour tiling against flying edges, the
//         volume change of smoothing, the repair and TetGen check of the animation mesh, the symmetry plane
//         against the truth — and the meshes as OFF files in the output folder.
//
// The same chain as pipelines/animation_mesh.yaml, as library calls. Run:
//   build/notebooks/notebook_02_animation_mesh <repository root> <output folder>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "fem/tetgen_check.h"
#include "io/mesh_writer.h"
#include "phantom/phantom.h"
#include "surface/contour_tiling.h"
#include "surface/decimation.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface/mesh_repair.h"
#include "surface/mirror_mesh.h"
#include "surface/smoothing.h"
#include "surface/surface_distance.h"
#include "surface/symmetry_plane.h"
#include "volume/connected_components.h"
#include "volume/fill_holes.h"
#include "volume/surface_field.h"
#include "volume/thin_structure_removal.h"
#include "volume/threshold_mask.h"
#include "volume/threshold_suggestion.h"

using namespace ivorybill;
using phantom::Tissue;

static double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // every line out before a failure's message
  const std::filesystem::path out = argc > 2 ? argv[2] : "notebook_02_out";
  std::filesystem::create_directories(out);
  // The accuracy targets are printed as met or not; the notebook fails (as a test) only when a result is
  // broken — a mesh not closed, a plane far off — so a target still being worked on does not hide the rest.
  bool ok = true;
  auto target = [](bool met, const char* what) { std::printf("  target %s: %s\n", met ? "met" : "NOT met", what); };
  auto check = [&](bool passed, const char* what) {
    if (!passed) std::printf("  FAILED: %s\n", what);
    ok = ok && passed;
  };

  // 1. A feathered specimen: 21 remiges a wing and 12 rectrices, 0.3 mm vanes of skin-like density.
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  po.feathers = true;
  const phantom::Phantom ph = phantom::make_phantom(po);
  const Volume& hu = ph.ct;
  const auto truth = phantom::SpecimenTruth::from_json(ph.truth);
  const double voxel = surface::distance_voxel_size_mm(hu.geometry);
  const volume::ThresholdSuggestion t = volume::suggest_thresholds(hu);
  std::printf("CT %lld x %lld x %lld, voxel %.2f mm; skin threshold %.0f HU\n", (long long)hu.geometry.dims[0],
              (long long)hu.geometry.dims[1], (long long)hu.geometry.dims[2], voxel, t.air_tissue_hu);

  // 2. The skin mask keeps what a threshold keeps — feathers included — then the thin sheets go. Thickness
  //    is measured from partial volume, so sub-voxel vanes (0.3 mm) and the patagium (1.2 mm) differ.
  LabelMap skin = volume::threshold_mask(hu, t.air_tissue_hu);
  volume::fill_holes(skin);
  volume::remove_small_components(skin, 50.0);
  auto t0 = std::chrono::steady_clock::now();
  volume::ThinStructureOptions thin;
  const volume::ThinStructureResult removed = volume::remove_thin_structures(hu, skin, thin);
  const double removal_s = seconds_since(t0);
  std::int64_t both = 0, in_mask = 0, in_truth = 0, feathers = 0, feathers_left = 0, patagium = 0, patagium_kept = 0;
  for (std::size_t v = 0; v < skin.voxels.size(); ++v) {
    const auto label = static_cast<Tissue>(ph.tissue.voxels[v]);
    const bool m = skin.voxels[v] != 0, truth_skin = label != Tissue::air && label != Tissue::feather;
    both += m && truth_skin;
    in_mask += m;
    in_truth += truth_skin;
    feathers += label == Tissue::feather;
    feathers_left += m && label == Tissue::feather;
    patagium += label == Tissue::patagium;
    patagium_kept += m && label == Tissue::patagium;
  }
  const double dice = 2.0 * both / double(in_mask + in_truth);
  std::printf(
      "feathers removed: %.0f mm3 in %.1f s; skin Dice %.4f, feather voxels left %.2f%%, patagium kept %.1f%%\n",
      removed.removed_mm3, removal_s, dice, 100.0 * feathers_left / feathers, 100.0 * patagium_kept / patagium);
  target(dice >= 0.98, "skin Dice >= 0.98");
  target(feathers_left <= 0.02 * feathers, "at most 2 % of feather voxels left");
  target(patagium_kept >= 0.95 * patagium, "at least 95 % of patagium voxels kept");
  check(dice >= 0.98 && patagium_kept >= 0.9 * patagium, "feather removal keeps the body and the patagium");

  // 3. Two surfaces of the same edited field: flying edges, and contour tiling (thesis 4.2.1).
  const Volume field = volume::surface_field(hu, skin, t.air_tissue_hu, t.air_tissue_hu + 500, t.air_tissue_hu - 500);
  t0 = std::chrono::steady_clock::now();
  surface::IsosurfaceOptions iso;
  iso.isovalue_hu = t.air_tissue_hu;
  const TriMesh iso_mesh = surface::extract_isosurface(field, iso);
  const double iso_s = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  const surface::ContourTilingResult tiled = surface::contour_tiling(field, t.air_tissue_hu);
  const double tiling_s = seconds_since(t0);
  auto skin_distance = [&](const TriMesh& m) {
    return surface::distance_to_sdf(
        m, [&](const glm::dvec3& p) { return truth.skin_signed_distance(p); }, voxel);
  };
  const auto d_iso = skin_distance(iso_mesh), d_tiled = skin_distance(tiled.mesh);
  const surface::MeshMetrics m_tiled = surface::compute_mesh_metrics(tiled.mesh);
  std::printf("flying edges:   %zu triangles, %.3f s, p95 distance to truth %.3f voxel\n", iso_mesh.triangle_count(),
              iso_s, d_iso.p95_voxels);
  std::printf(
      "contour tiling: %zu triangles, %.3f s, p95 distance to truth %.3f voxel, %lld branchings, %lld caps, "
      "closed %s, manifold %s\n",
      tiled.mesh.triangle_count(), tiling_s, d_tiled.p95_voxels, (long long)tiled.branchings, (long long)tiled.caps,
      m_tiled.closed ? "yes" : "no", m_tiled.edge_manifold ? "yes" : "no");
  target(d_iso.p95_voxels <= 1.0, "skin p95 distance to the truth after feather removal <= 1 voxel");
  check(m_tiled.closed && m_tiled.edge_manifold, "contour tiling closed and manifold");

  // 4. Smoothing with a volume budget: the stage measures the enclosed volume before and after.
  surface::SmoothingOptions so;
  so.correction = surface::SmoothingOptions::Correction::rescale;  // one closed body: rescale restores it best
  const surface::SmoothingResult smoothed = surface::smooth_mesh_within_budget(iso_mesh, so);
  std::printf("smoothing: volume %.0f -> %.0f mm3 (%+.4f%%, budget %.1f%%)\n", smoothed.volume_before_mm3,
              smoothed.volume_after_mm3, 100 * smoothed.relative_change, 100 * so.volume_budget);

  // 5. An animation mesh: 20000 vertices, then closed, manifold, oriented, free of self-intersections.
  surface::DecimationOptions dec;
  dec.target_vertices = 20000;
  const TriMesh decimated = surface::decimate_mesh(smoothed.mesh, dec);
  const surface::RepairResult repaired = surface::repair_mesh(decimated);
  const fem::TetgenCheckResult tet = fem::tetgen_check(repaired.mesh);
  std::printf("animation mesh: %zu vertices, %.0f mm3; %s; TetGen -d: %zu intersecting triangles\n",
              repaired.mesh.vertex_count(), repaired.report.volume_after_mm3,
              repaired.report.valid() ? "closed, manifold, oriented, no self-intersections"
                                      : repaired.report.problems().c_str(),
              tet.intersecting_triangles.size());
  check(repaired.report.valid() && tet.self_intersection_free, "animation mesh valid and passes TetGen -d");
  check(std::abs(repaired.report.volume_after_mm3 - smoothed.volume_after_mm3) < 0.01 * smoothed.volume_after_mm3,
        "decimation and repair keep the volume within 1 %");
  io::write_mesh(out / "skin_animation.off", repaired.mesh, io::MeshFormat::off);

  // 6. The bilateral plane, fitted to the mesh and its mirror image, against the truth (body y = 0).
  const surface::SymmetryPlaneResult sym = surface::fit_symmetry_plane(repaired.mesh);
  const auto& axes = ph.truth.at("axes");
  Plane true_plane;
  true_plane.normal = glm::dvec3(axes["left"][0], axes["left"][1], axes["left"][2]);
  for (const auto& j : ph.truth.at("joints"))
    if (j.at("name") == "root") true_plane.point = glm::dvec3(j["centre_mm"][0], j["centre_mm"][1], j["centre_mm"][2]);
  const double angle = surface::plane_angle_deg(true_plane, sym.plane);
  const double offset = std::abs(surface::plane_offset_mm(true_plane, sym.plane));
  std::printf("symmetry plane: %.3f deg and %.3f voxel from the truth; asymmetry p95 %.2f mm\n", angle, offset / voxel,
              sym.asymmetry.at(0).summary.p95_mm);
  check(angle <= 0.5 && offset <= 0.5 * voxel, "symmetry plane within 0.5 deg and 0.5 voxel of the truth");

  // 7. The left side replaced by the mirror of the right (the real left wing held lead and damage).
  const TriMesh mirrored = surface::mirror_half(repaired.mesh, sym.plane, surface::KeepSide::negative);
  const surface::MeshMetrics mm = surface::compute_mesh_metrics(mirrored);
  std::printf("left from right: %zu triangles, closed %s, volume %.0f mm3\n", mirrored.triangle_count(),
              mm.closed ? "yes" : "no", mm.enclosed_volume_mm3);
  check(
      mm.closed && std::abs(mm.enclosed_volume_mm3 - repaired.report.volume_after_mm3) < 0.02 * mm.enclosed_volume_mm3,
      "the mirrored mesh is closed and keeps the volume within 2 %");
  io::write_mesh(out / "skin_left_from_right.off", mirrored, io::MeshFormat::off);

  std::printf("%s\n", ok ? "notebook 02: ok" : "notebook 02: a result is broken");
  return ok ? 0 : 1;
}
