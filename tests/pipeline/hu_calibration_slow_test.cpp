// Calibration end to end: the sample phantom in HU, and the same scan stored under two affine maps of its
// values (a uint16 micro-CT-like stack, 12.5 grey levels per HU from 0 at −1024 HU, reaching 51187, and an
// int16 with a negative offset and a coarser slope, 0.75 HU − 2000). Each goes through load (calibrate:
// auto), thresholds (suggested), skin_mask and skin_surface; the skin surfaces of the stored scans must lie
// on that of the HU scan: area-weighted 95th percentile of the distance <= 0.25 voxel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/text.h"
#include "io/mesh_writer.h"
#include "io/nrrd_writer.h"
#include "phantom/phantom.h"
#include "pipeline/pipeline_config.h"
#include "pipeline/runner.h"
#include "support/test_support.h"
#include "surface/mesh_distance.h"
#include "surface/surface_distance.h"

namespace ivorybill::pipeline {
namespace {

const char* skin_pipeline =
    "pipeline: calibration\ninput: {}\nstages:\n  load: {{}}\n  thresholds: {{}}\n  skin_mask: {{}}\n"
    "  skin_surface: {{}}\n";

// Raw voxels stored = round(a * HU + b) as T, with a JSON sidecar of the phantom's geometry.
template <class T>
void write_mapped(const std::filesystem::path& raw, const Volume& hu, double a, double b, const char* type) {
  std::string bytes(hu.voxels.size() * sizeof(T), '\0');
  for (std::size_t n = 0; n < hu.voxels.size(); ++n) {
    const T stored = static_cast<T>(std::nearbyint(a * hu.voxels[n] + b));
    std::memcpy(bytes.data() + n * sizeof(T), &stored, sizeof(T));
  }
  write_file_atomic(raw, bytes);
  const auto& g = hu.geometry;
  write_file_atomic(raw.string() + ".json",
                    fmt::format(R"({{"dims": [{}, {}, {}], "spacing": [{}, {}, {}], "origin": [{}, {}, {}], )"
                                R"("scalar_type": "{}"}})",
                                g.dims[0], g.dims[1], g.dims[2], g.spacing.x, g.spacing.y, g.spacing.z, g.origin.x,
                                g.origin.y, g.origin.z, type));
}

struct SkinRun {
  TriMesh skin;
  nlohmann::json metrics;
};

SkinRun run_skin(const std::filesystem::path& dir, const std::string& input, const std::string& name) {
  write_file_atomic(dir / (name + ".yaml"), fmt::format(fmt::runtime(skin_pipeline), input));
  RunOptions o;
  o.out = dir / ("run_" + name);
  o.command_line = "test";
  RunOutcome r = run_pipeline(load_pipeline(dir / (name + ".yaml"), {}), o);
  SkinRun s;
  s.skin = io::read_mesh(r.run_dir / "skin.vtp");
  s.metrics = nlohmann::json::parse(read_file(r.run_dir / "metrics.json"));
  return s;
}

TEST(HuCalibrationSlow, AffinelyStoredPhantomGivesTheSameSkin) {
  ivorybill::testing::ScratchDir dir;
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  const phantom::Phantom p = phantom::make_phantom(po);
  io::write_nrrd(dir / "hu.nrrd", p.ct);
  write_mapped<std::uint16_t>(dir / "grey.raw", p.ct, 12.5, 12.5 * 1024, "uint16");
  write_mapped<std::int16_t>(dir / "offset.raw", p.ct, 0.75, -2000, "int16");

  const SkinRun hu = run_skin(dir.path(), "hu.nrrd", "hu");
  EXPECT_EQ(hu.metrics["load"]["calibration"]["detected_hu"], true);
  EXPECT_EQ(hu.metrics["load"]["calibration"]["calibrated"], false);
  const surface::MeshDistanceField hu_skin(hu.skin);
  const double voxel = surface::distance_voxel_size_mm(p.ct.geometry);

  struct Case {
    const char* name;
    const char* input;
    double a, b;
  };
  for (const Case& c : {Case{"grey", "grey.raw", 12.5, 12.5 * 1024}, Case{"offset", "offset.raw", 0.75, -2000}}) {
    const SkinRun run = run_skin(dir.path(), c.input, c.name);
    const nlohmann::json& cal = run.metrics["load"]["calibration"];
    EXPECT_EQ(cal["calibrated"], true) << c.name;
    EXPECT_EQ(cal["detected_hu"], false) << c.name;
    // The calibration undoes the map: HU = stored / a − b / a, within the modes' placement.
    const double slope = cal["stored_to_hu"]["slope"].get<double>(), intercept = cal["stored_to_hu"]["intercept_hu"];
    EXPECT_NEAR(slope * c.a, 1.0, 0.01) << c.name;
    for (double level : {-1000.0, 60.0}) EXPECT_NEAR(slope * (c.a * level + c.b) + intercept, level, 5) << c.name;
    const double hu_threshold = hu.metrics["thresholds"]["air_tissue_hu"].get<double>();
    const double threshold = run.metrics["thresholds"]["air_tissue_hu"].get<double>();

    const surface::SurfaceDistanceStats to_hu = surface::distance_to_sdf(
        run.skin, [&](const glm::dvec3& q) { return hu_skin.unsigned_distance(q); }, voxel);
    const surface::MeshDistanceField own(run.skin);
    const surface::SurfaceDistanceStats from_hu = surface::distance_to_sdf(
        hu.skin, [&](const glm::dvec3& q) { return own.unsigned_distance(q); }, voxel);
    std::printf(
        "%-6s stored->HU %.6g x %+.6g; air %.6g tissue %.6g stored; skin threshold %.2f HU (HU scan %.2f); "
        "skin to HU skin: mean %.4f p95 %.4f max %.4f voxel; HU skin to it: p95 %.4f voxel\n",
        c.name, slope, intercept, cal["air_stored"].get<double>(), cal["tissue_stored"].get<double>(), threshold,
        hu_threshold, to_hu.mean_voxels, to_hu.p95_voxels, to_hu.max_voxels, from_hu.p95_voxels);
    EXPECT_LE(to_hu.p95_voxels, 0.25) << c.name;
    EXPECT_LE(from_hu.p95_voxels, 0.25) << c.name;
  }
}

}  // namespace
}  // namespace ivorybill::pipeline
