// The animation-mesh chain on the sample phantom, built in code: isosurfaces of the raw CT (skin at -500 HU,
// bone at +300 HU), smoothing within the default 0.5 % volume budget, decimation to the stage's default
// vertex counts, CGAL repair, and TetGen's -d check (library) finding no intersecting faces.
#include <gtest/gtest.h>

#include "fem/tetgen_check.h"
#include "phantom/phantom.h"
#include "surface/decimation.h"
#include "surface/isosurface.h"
#include "surface/mesh_metrics.h"
#include "surface/mesh_repair.h"
#include "surface/smoothing.h"

namespace ivorybill {
namespace {

struct Case {
  const char* name;
  double isovalue_hu;
  std::int64_t target_vertices;
};

TEST(AnimationMeshSample, SmoothDecimateRepairPassesTetgen) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  const phantom::Phantom ph = phantom::make_phantom(po);
  for (const Case& k : {Case{"skin", -500.0, 20000}, Case{"skeleton", 300.0, 30000}}) {
    SCOPED_TRACE(k.name);
    surface::IsosurfaceOptions iso;
    iso.isovalue_hu = k.isovalue_hu;
    const TriMesh raw = surface::extract_isosurface(ph.ct, iso);
    const surface::SmoothingResult s = surface::smooth_mesh_within_budget(raw, {});
    EXPECT_LE(std::abs(s.relative_change), 0.005);
    EXPECT_LE(s.max_component_relative_change, 0.005);
    TriMesh mesh = s.mesh;
    if (static_cast<std::int64_t>(mesh.vertex_count()) > k.target_vertices) {
      surface::DecimationOptions d;
      d.target_vertices = k.target_vertices;
      const surface::DecimationResult r = surface::decimate(mesh, d);
      EXPECT_NEAR(r.vertices_after, k.target_vertices, 0.01 * k.target_vertices);
      mesh = r.mesh;
    }
    surface::RepairOptions ro;
    ro.min_component_volume_mm3 = 5.0;  // the stage's default (bone_mask.min_island_mm3)
    const surface::RepairResult rep = surface::repair_mesh(mesh, ro);
    EXPECT_TRUE(rep.report.valid()) << rep.report.problems();
    const double change = (rep.report.volume_after_mm3 - s.volume_before_mm3) / s.volume_before_mm3;
    EXPECT_LT(std::abs(change), 0.01) << "volume change through smoothing, decimation and repair";
    const fem::TetgenCheckResult t = fem::tetgen_check(rep.mesh);
    EXPECT_TRUE(t.detect_ran) << t.error;
    EXPECT_TRUE(t.self_intersection_free) << t.intersecting_triangles.size() << " intersecting triangles";
    RecordProperty(std::string(k.name) + "_smoothing_change", std::to_string(s.relative_change));
    std::printf(
        "%s: smoothing %+.4f %%, %lld comps (%lld corrected); repair %s; total %+.4f %%; repair %.2f s, "
        "tetgen -d %.2f s, %zu intersecting\n",
        k.name, 100 * s.relative_change, static_cast<long long>(s.components),
        static_cast<long long>(s.corrected_components), rep.report.to_json().dump().c_str(), 100 * change,
        rep.report.seconds, t.detect_seconds, t.intersecting_triangles.size());
  }
}

}  // namespace
}  // namespace ivorybill
