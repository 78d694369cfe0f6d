// The sample preset (256 x 256 x 160, the thesis field): label volumes within 1% of the truth, the same
// long-bone lengths in both poses from the bones label maps, HU of deep bone, speed. Labelled slow.
#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "phantom_test_util.h"

using namespace ivorybill;
using namespace ivorybill::phantom;
using namespace ivorybill::phantom::testing;

namespace {
const Phantom& sample(Pose pose, bool extras = false) {
  static std::unique_ptr<Phantom> cache[2][2];
  auto& slot = cache[pose == Pose::spread][extras];
  if (!slot) {
    PhantomOptions o;
    o.preset = Preset::sample;
    o.pose = pose;
    o.feathers = extras;
    o.metal = extras;
    const auto t0 = std::chrono::steady_clock::now();
    slot = std::make_unique<Phantom>(make_phantom(o));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[sample %s%s] make_phantom %.2f s\n", to_string(pose).c_str(), extras ? " +feathers +metal" : "", s);
    EXPECT_LT(s, 10.0);
  }
  return *slot;
}
}  // namespace

TEST(PhantomSample, LabelVolumesAgreeWithTruth) {
  for (Pose pose : {Pose::tucked, Pose::spread})
    for (bool extras : {false, true}) {
      const Phantom& ph = sample(pose, extras);
      const VolumeAgreement soft = agreement(ph, Tissue::soft_tissue), bone = agreement(ph, Tissue::bone);
      const VolumeAgreement skin = skin_agreement(ph), patagium = agreement(ph, Tissue::patagium);
      EXPECT_LT(std::abs(soft.relative_error()), 0.01);
      EXPECT_LT(std::abs(bone.relative_error()), 0.01);
      EXPECT_LT(std::abs(skin.relative_error()), 0.01);
      EXPECT_LT(std::abs(patagium.relative_error()), 0.03);
      std::printf("[sample %s%s] soft %+.2f%%  bone %+.2f%%  skin %+.2f%%  patagium %+.2f%%", to_string(pose).c_str(),
                  extras ? " +f+m" : "", 100 * soft.relative_error(), 100 * bone.relative_error(),
                  100 * skin.relative_error(), 100 * patagium.relative_error());
      if (extras) {
        const VolumeAgreement fe = agreement(ph, Tissue::feather), me = agreement(ph, Tissue::metal);
        std::printf("  feather %+.1f%%  metal %.1f vs %.1f mm3", 100 * fe.relative_error(), me.label_mm3, me.truth_mm3);
        EXPECT_LT(std::abs(fe.relative_error()), 0.10);  // 0.3 mm vanes in ~1 mm voxels: reported
      }
      std::printf("\n");
    }
}

TEST(PhantomSample, SameLongBoneLengthsInBothPoses) {
  const Phantom& a = sample(Pose::tucked);
  const Phantom& b = sample(Pose::spread);
  const SpecimenTruth t = SpecimenTruth::from_json(a.truth);
  for (const char* side : {"l_", "r_"})
    for (const char* name : {"humerus", "radius", "ulna", "carpometacarpus", "femur", "tibiotarsus", "tarsometatarsus"}) {
      const int id = t.bone(std::string(side) + name).id;
      const double la = moment_length(a.bones, id), lb = moment_length(b.bones, id);
      std::printf("[sample] %s%-16s moment length tucked %6.2f spread %6.2f (%+.2f%%)\n", side, name, la, lb,
                  100 * (lb - la) / la);
      EXPECT_NEAR(la, lb, 0.015 * la) << side << name;
    }
}

TEST(PhantomSample, MetalAndBoneHu) {
  const Phantom& ph = sample(Pose::tucked, true);
  // The 3.2 mm pellet spans ~3 voxels: partial volume and blur keep its peak below the nominal 3071.
  const int peak = *std::max_element(ph.ct.voxels.begin(), ph.ct.voxels.end());
  std::printf("[sample] pellet peak %d HU\n", peak);
  EXPECT_GT(peak, 1800);
  const SpecimenTruth t = SpecimenTruth::from_json(ph.truth);
  const auto& g = ph.ct.geometry;
  double s = 0, s2 = 0;
  long long n = 0;
  for (std::size_t idx = 0; idx < ph.tissue.voxels.size(); ++idx) {
    if (ph.tissue.voxels[idx] != static_cast<std::uint8_t>(Tissue::bone)) continue;
    const std::int64_t i = idx % g.dims[0], j = (idx / g.dims[0]) % g.dims[1], k = idx / (g.dims[0] * g.dims[1]);
    const glm::dvec3 p = g.index_to_physical(glm::dvec3(i, j, k));
    if (t.bone_signed_distance(p) > -2.2) continue;
    s += ph.ct.voxels[idx];
    s2 += double(ph.ct.voxels[idx]) * ph.ct.voxels[idx];
    ++n;
  }
  ASSERT_GT(n, 50);
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  std::printf("[sample HU] deep bone: n %lld mean %.1f sd %.1f\n", n, mean, sd);
  EXPECT_NEAR(mean, hu_bone, 10.0);
  EXPECT_NEAR(sd, 20.0, 4.0);
}
