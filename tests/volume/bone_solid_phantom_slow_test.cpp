// The solid bone mask (bone_mask.solid) on the medium phantom (0.52 x 0.52 x 1.036 mm voxels): the envelope,
// material and cavities of the mask against the truth's volumes, the shells (solid = false) as the baseline,
// and the pieces named by the truth. Measured: envelope -4.5 % (shells -38 %), material -2.4 %, pneumatic air
// 2419 of 2845 mm3.
#include <gtest/gtest.h>

#include <cstdio>

#include "phantom/phantom.h"
#include "pipeline/stages/masks.h"

namespace ivorybill {
namespace {

double percent(double measured, double truth) { return 100.0 * (measured - truth) / truth; }

TEST(BoneSolidPhantomSlow, MediumEnvelopeMaterialAndCavities) {
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::medium;
  const phantom::Phantom p = phantom::make_phantom(po);
  const auto& volumes = p.truth["volumes"];
  const double true_envelope = volumes["bone_enclosed_mm3"].get<double>();
  const double true_material = volumes["labels_mm3"]["bone"].get<double>();
  const double true_air = volumes["pneumatic_cavity_mm3"].get<double>();
  pipeline::stages::MaskSettings ms;
  ms.threshold_hu = 530.0;  // midway between soft tissue (+60) and bone (+1000), as the thresholds stage suggests
  nlohmann::json shell_metrics, solid_metrics;
  ms.solid = false;  // the default of MaskSettings
  pipeline::stages::compute_mask(p.ct, ms, nullptr, shell_metrics);
  ms.solid = true;
  const LabelMap solid = pipeline::stages::compute_mask(p.ct, ms, nullptr, solid_metrics);
  const double shell = shell_metrics["mask_mm3"].get<double>();
  const double envelope = solid_metrics["mask_mm3"].get<double>();
  const double material = solid_metrics["material_mm3"].get<double>();
  std::printf("envelope %.0f mm3 (%+.1f %%; shells %+.1f %%), material %.0f mm3 (%+.1f %%), truth %.0f / %.0f mm3\n",
              envelope, percent(envelope, true_envelope), percent(shell, true_envelope), material,
              percent(material, true_material), true_envelope, true_material);
  EXPECT_LT(percent(shell, true_envelope), -30.0);  // the shells miss the cavities
  EXPECT_NEAR(percent(envelope, true_envelope), 0.0, 6.0);
  EXPECT_NEAR(percent(material, true_material), 0.0, 4.0);
  // The pneumatized humeri: their air is found and counted as cavity.
  const Volume part = [&] {
    Volume v;
    v.geometry = solid.geometry;
    v.voxels.resize(solid.voxels.size());
    const glm::dvec3 first = p.ct.geometry.physical_to_index(solid.geometry.origin);
    for (std::int64_t k = 0; k < solid.geometry.dims[2]; ++k)
      for (std::int64_t j = 0; j < solid.geometry.dims[1]; ++j)
        for (std::int64_t i = 0; i < solid.geometry.dims[0]; ++i)
          v.at(i, j, k) = p.ct.at(i + std::llround(first.x), j + std::llround(first.y), k + std::llround(first.z));
    return v;
  }();
  std::int64_t air = 0, interior = 0;
  for (std::size_t v = 0; v < solid.voxels.size(); ++v)
    if (solid.voxels[v] == volume::kBoneInterior) ++interior, air += part.voxels[v] < -470;
  const double voxel_mm3 = solid.geometry.voxel_volume_mm3();
  std::printf("cavity %.0f mm3, of it air %.0f mm3 (truth %.0f mm3)\n", interior * voxel_mm3, air * voxel_mm3,
              true_air);
  EXPECT_NEAR(static_cast<double>(air) * voxel_mm3, true_air, 0.25 * true_air);
  EXPECT_NEAR(static_cast<double>(interior) * voxel_mm3, true_envelope - true_material,
              0.25 * (true_envelope - true_material));
}

}  // namespace
}  // namespace ivorybill
