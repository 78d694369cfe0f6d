// The project's connected components (volume/connected_components.h) and Euclidean distance transform
// (volume/distance_transform.h) against VTK's vtkImageConnectivityFilter and vtkImageEuclideanDistance, on
// the bone mask the rig stage separates: the sample phantom's CT (tucked), thresholded at the suggested
// tissue/bone level with the thin-cortex hysteresis at 250 HU (pipelines/rig.yaml), specks below 5 mm³
// dropped. Optionally a larger phantom preset (--preset medium: half the thesis resolution).
//
// Per algorithm the median wall time of --repeats runs (default 7) at the default thread count and on one
// thread (tbb::global_control for the project's code, vtkMultiThreader's global limit for VTK's), and the
// ratio VTK / ours. The answers are compared too: component counts (VTK labels face-connected regions only,
// so the comparison is at 6-connectivity; 26-connectivity, which the project uses for bones, is timed
// alongside) and the largest difference of the squared distances (mm²).
//
//   build/bench/volume_algorithms_bench [--repeats N] [--preset sample|medium]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <vtkDataArray.h>
#include <vtkImageConnectivityFilter.h>
#include <vtkImageData.h>
#include <vtkImageEuclideanDistance.h>
#include <vtkMultiThreader.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnsignedCharArray.h>

#include "phantom/phantom.h"
#include "volume/connected_components.h"
#include "volume/distance_transform.h"
#include "volume/thin_cortex_bone_mask.h"
#include "volume/threshold_suggestion.h"

using namespace ivorybill;

namespace {

double median_ms(int repeats, const std::function<void()>& run) {
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

vtkNew<vtkImageData> to_vtk(const LabelMap& m) {
  vtkNew<vtkImageData> img;
  const auto& g = m.geometry;
  img->SetDimensions(static_cast<int>(g.dims[0]), static_cast<int>(g.dims[1]), static_cast<int>(g.dims[2]));
  img->SetSpacing(g.spacing.x, g.spacing.y, g.spacing.z);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  std::copy(m.voxels.begin(), m.voxels.end(), static_cast<std::uint8_t*>(img->GetScalarPointer()));
  return img;
}

struct Row {
  std::string what;
  double ours_ms = 0, vtk_ms = 0;
};

void print(const Row& r) {
  std::printf("  %-46s ours %8.2f ms   vtk %8.2f ms   vtk/ours %6.2f\n", r.what.c_str(), r.ours_ms, r.vtk_ms,
              r.vtk_ms / r.ours_ms);
}

// Times every algorithm and compares the answers; false when ours and VTK disagree on the regions, or when our
// distance differs from the exact one where ours and VTK's differ most.
bool run_all(const LabelMap& mask, int repeats, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  vtkMultiThreader::SetGlobalMaximumNumberOfThreads(threads);
  std::printf("threads: %d\n", threads);
  vtkNew<vtkImageData> img = to_vtk(mask);

  // Connected components: every region labelled (VTK: face-connected, labels by size rank).
  std::uint32_t ours6 = 0, ours26 = 0;
  int vtk_regions = 0;
  Row cc6{"components, 6-connected (label all)"};
  cc6.ours_ms =
      median_ms(repeats, [&] { ours6 = volume::label_runs(mask, true, volume::Connectivity::faces6).component_count; });
  cc6.vtk_ms = median_ms(repeats, [&] {
    vtkNew<vtkImageConnectivityFilter> f;
    f->SetInputData(img);
    f->SetScalarRange(1, 255);
    f->SetExtractionModeToAllRegions();
    f->SetLabelModeToSizeRank();
    f->SetLabelScalarTypeToInt();
    f->Update();
    vtk_regions = f->GetNumberOfExtractedRegions();
  });
  print(cc6);
  Row cc26{"components, 26-connected, ours vs vtk 6-conn."};
  cc26.ours_ms = median_ms(
      repeats, [&] { ours26 = volume::label_runs(mask, true, volume::Connectivity::full26).component_count; });
  cc26.vtk_ms = cc6.vtk_ms;
  print(cc26);
  Row stats{"component statistics (26), ours vs vtk 6-conn."};
  stats.ours_ms = median_ms(repeats, [&] { (void)volume::component_stats(mask); });
  stats.vtk_ms = cc6.vtk_ms;
  print(stats);
  const bool regions_agree = static_cast<int>(ours6) == vtk_regions;
  std::printf("    regions: ours %u (6-conn.), %u (26-conn.); vtk %d (6-conn.)%s\n", ours6, ours26, vtk_regions,
              regions_agree ? "" : "  MISMATCH");

  // Distance transform: squared distance to the nearest zero voxel, mm² (anisotropic spacing).
  volume::IndexBox all;
  all.hi = mask.geometry.dims;
  std::vector<float> ours_d2;
  vtkNew<vtkImageEuclideanDistance> edt;
  Row dt{"squared distance to background (EDT)"};
  dt.ours_ms = median_ms(repeats, [&] {
    ours_d2 = volume::squared_distance_mm2(mask, volume::DistanceSites::background, all, volume::BeyondBox::no_sites);
  });
  dt.vtk_ms = median_ms(repeats, [&] {
    edt->SetInputData(img);
    edt->SetAlgorithmToSaito();
    edt->ConsiderAnisotropyOn();
    edt->InitializeOn();
    edt->Modified();
    edt->Update();
  });
  print(dt);
  Row dtb{"distance to background, border as background"};
  dtb.ours_ms = median_ms(repeats, [&] { (void)volume::distance_to_background_mm(mask); });
  dtb.vtk_ms = dt.vtk_ms;
  print(dtb);
  // VTK's result in mm² (it scales by spacing with ConsiderAnisotropy); compare over the mask's voxels.
  // Where they differ, the exact answer (every background voxel tried) says which is right.
  vtkDataArray* vd = edt->GetOutput()->GetPointData()->GetScalars();
  // With ConsiderAnisotropy VTK weighs the axes by their spacing relative to the i axis: its distances come
  // in units of the i spacing.
  const double vtk_unit_mm2 = mask.geometry.spacing.x * mask.geometry.spacing.x;
  double worst = 0;
  std::size_t worst_v = 0, differ = 0, inside = 0;
  for (std::size_t v = 0; v < mask.voxels.size(); ++v) {
    if (!mask.voxels[v]) continue;
    ++inside;
    const double e = std::abs(vtk_unit_mm2 * vd->GetTuple1(static_cast<vtkIdType>(v)) - ours_d2[v]);
    differ += e > 1e-3;
    if (e > worst) worst = e, worst_v = v;
  }
  std::printf("    squared distances over the %zu mask voxels: %zu differ by more than 0.001 mm2, the most by %.3g mm2",
              inside, differ, worst);
  bool ours_exact = true;
  if (worst > 1e-3) {
    const auto& g = mask.geometry;
    const auto s = static_cast<std::int64_t>(worst_v);
    const glm::dvec3 at(s % g.dims[0], (s / g.dims[0]) % g.dims[1], s / (g.dims[0] * g.dims[1]));
    double exact = INFINITY;
    for (std::size_t w = 0; w < mask.voxels.size(); ++w) {
      if (mask.voxels[w]) continue;
      const auto t = static_cast<std::int64_t>(w);
      const glm::dvec3 d =
          (glm::dvec3(t % g.dims[0], (t / g.dims[0]) % g.dims[1], t / (g.dims[0] * g.dims[1])) - at) * g.spacing;
      exact = std::min(exact, glm::dot(d, d));
    }
    ours_exact = std::abs(ours_d2[worst_v] - exact) <= 1e-3 * std::max(1.0, exact);
    std::printf(" (there: ours %.4f, vtk %.4f, exact %.4f mm2)%s", ours_d2[worst_v],
                vtk_unit_mm2 * vd->GetTuple1(static_cast<vtkIdType>(worst_v)), exact, ours_exact ? "" : "  OURS WRONG");
  }
  std::printf("\n");
  return regions_agree && ours_exact;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 7;
  phantom::Preset preset = phantom::Preset::sample;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--repeats") && a + 1 < argc)
      repeats = std::max(1, std::atoi(argv[++a]));
    else if (!std::strcmp(argv[a], "--preset") && a + 1 < argc)
      preset = phantom::parse_preset(argv[++a]);
    else {
      std::fprintf(stderr, "usage: %s [--repeats N] [--preset sample|medium]\n", argv[0]);
      return 2;
    }
  }
  phantom::PhantomOptions po;
  po.preset = preset;
  const phantom::Phantom ph = phantom::make_phantom(po);
  volume::ThinCortexOptions tc;
  tc.core_hu = volume::suggest_thresholds(ph.ct).tissue_bone_hu;
  tc.low_hu = 250;
  LabelMap mask = volume::thin_cortex_bone_mask(ph.ct, tc).mask;
  volume::remove_small_components(mask, 5.0);
  std::int64_t bone = 0;
  for (const auto v : mask.voxels) bone += v != 0;
  const auto& g = mask.geometry;
  std::printf(
      "bone mask: %s phantom, %lld x %lld x %lld voxels (%.3g x %.3g x %.3g mm), %lld bone voxels (%.1f%%), "
      "median of %d runs\n",
      phantom::to_string(preset).c_str(), static_cast<long long>(g.dims[0]), static_cast<long long>(g.dims[1]),
      static_cast<long long>(g.dims[2]), g.spacing.x, g.spacing.y, g.spacing.z, static_cast<long long>(bone),
      100.0 * static_cast<double>(bone) / static_cast<double>(g.voxel_count()), repeats);
  const bool agree = run_all(mask, repeats, static_cast<int>(tbb::info::default_concurrency()));
  if (!run_all(mask, repeats, 1) || !agree) {
    std::fprintf(stderr, "volume_algorithms_bench: the answers disagree (see MISMATCH / OURS WRONG above)\n");
    return 1;
  }
  return 0;
}
