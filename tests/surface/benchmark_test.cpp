// Timings at the thesis's scan size (1024 x 1024 x 515 int16, ~1 GB) with three ellipsoids giving ~1 M
// triangles. Disabled: run by hand with
//   ./tests/ivorybill_surface_tests --gtest_also_run_disabled_tests --gtest_filter='*ThesisSize*'
#include <chrono>
#include <cstdio>

#include <gtest/gtest.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "surface/decimation.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface/smoothing.h"

namespace ivorybill::surface {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(SurfaceBenchmark, DISABLED_ThesisSizeVolume) {
  Volume v;
  v.geometry.dims = {1024, 1024, 515};
  v.geometry.spacing = {0.1, 0.1, 0.1};
  v.voxels.resize(static_cast<std::size_t>(v.geometry.voxel_count()));
  struct Ellipsoid {
    glm::dvec3 centre, axes;  // voxels
  };
  const Ellipsoid e[3] = {{{300, 400, 250}, {180, 120, 100}}, {{700, 600, 260}, {150, 200, 90}},
                          {{520, 200, 240}, {90, 60, 120}}};
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, 515), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k)
      for (std::int64_t j = 0; j < 1024; ++j)
        for (std::int64_t i = 0; i < 1024; ++i) {
          double hu = -1000;
          for (const auto& el : e) {
            const glm::dvec3 q = (glm::dvec3(i, j, k) - el.centre) / el.axes;
            const double d = (glm::length(q) - 1.0) * glm::min(el.axes.x, glm::min(el.axes.y, el.axes.z));
            hu = std::max(hu, 1000.0 * std::tanh(-d / 3.0));
          }
          v.at(i, j, k) = static_cast<std::int16_t>(hu);
        }
  });
  auto t0 = std::chrono::steady_clock::now();
  IsosurfaceOptions iso;
  const TriMesh fe = extract_isosurface(v, iso);
  const double t_fe = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  iso.method = IsosurfaceMethod::openvdb;
  const TriMesh vdb = extract_isosurface(v, iso);
  const double t_vdb = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  const TriMesh smooth = smooth_mesh(fe, {});
  const double t_smooth = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  DecimationOptions dec;
  dec.reduction = 0.9;
  const DecimationResult d = decimate(smooth, dec);
  const double t_dec = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  const MeshMetrics m = compute_mesh_metrics(smooth);
  const double t_metrics = seconds_since(t0);
  std::printf("flying edges: %zu triangles in %.2f s\nopenvdb: %zu triangles in %.2f s\n"
              "windowed sinc 20 it. + volume rescale: %.2f s\nmeshopt decimation to 10%% (%lld triangles): %.2f s\n"
              "metrics: %.2f s (components %lld, closed %d)\n",
              fe.triangle_count(), t_fe, vdb.triangle_count(), t_vdb, t_smooth, static_cast<long long>(d.triangles_after),
              t_dec, t_metrics, static_cast<long long>(m.components), int(m.closed));
  EXPECT_EQ(m.components, 3);
}

}  // namespace
}  // namespace ivorybill::surface
