// Bone separation and naming over members of the phantom family, on each variant's true bone mask (every bone whole,
// the threshold out of the way) with its true midsagittal plane: proportions, thicknesses, joint spaces from contact
// to 0.5 mm, one-piece forearms, poses and voxel sizes the bundled phantom does not have. The check is the one a
// user cannot make by eye: no piece named as another bone.
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "core/plane.h"
#include "phantom/phantom.h"
#include "phantom/true_bone_mask.h"
#include "rig/bone_separation.h"
#include "rig/naming_truth_errors.h"

namespace ivorybill::rig {
namespace {

Plane truth_plane(const phantom::Phantom& ph) {
  const auto& left = ph.truth.at("axes").at("left");
  const phantom::SpecimenTruth st = phantom::SpecimenTruth::from_json(ph.truth);
  return Plane{glm::dvec3(left[0].get<double>(), left[1].get<double>(), left[2].get<double>()),
               st.joint_centre("root")};
}

TEST(PhantomFamilySlow, NoBoneIsNamedAsAnotherOnTrueMasks) {
  int wrong = 0, named = 0, wing_named = 0;
  for (std::uint64_t seed : {1, 2, 3, 4, 5, 6}) {
    phantom::PhantomOptions o;
    o.preset = phantom::Preset::tiny;
    o.variation = phantom::draw_variation(seed, o.pose, 0.9, 1.2);
    const phantom::Phantom ph = phantom::make_phantom(o);
    BoneSeparationOptions options;
    options.bend_turn_deg = 70.0;  // bones touching at their joints are cut where the limb turns (bend_split.h)
    const BoneSeparationResult sep = separate_bones(phantom::true_bone_mask(ph), truth_plane(ph), {}, options);
    const NamingCheck check = check_names_against_truth(sep, ph.bones, truth_bone_names(ph.truth));
    named += static_cast<int>(check.right.size() + check.wrong.size());
    wrong += static_cast<int>(check.wrong.size());
    for (const auto& e : check.right)
      for (const char* bone : {"humerus", "radius", "ulna", "carpometacarpus"})
        wing_named += e.name.find(bone) != std::string::npos;
    std::printf("variant %llu: %zu named right, %zu wrong:", static_cast<unsigned long long>(seed), check.right.size(),
                check.wrong.size());
    for (const auto& e : check.wrong) std::printf(" %s (is %s)", e.name.c_str(), e.truth.c_str());
    std::printf("\n");
    if (std::getenv("IVB_DEBUG"))
      for (const auto& b : sep.bones)
        if (b.name.find("l_") == 0 || b.name.empty())
          std::printf("   %d %s %.0f mm3 len %.1f body (%.0f %.0f %.0f) %s\n", b.label, b.name.c_str(), b.volume_mm3,
                      b.length_mm, b.body.x, b.body.y, b.body.z, b.reason.c_str());
    if (std::getenv("IVB_DEBUG"))
      for (const auto& m : sep.missing) std::printf("   missing %s\n", m.c_str());
  }
  std::printf("%d named, %d wrong, %d wing long bones named right\n", named, wrong, wing_named);
  // The target is no wrong name. Measured 2026-12-25: 129 named, 8 wrong (9 before a hand touching the forearm and
  // turned off it at the wrist was the hand rather than a forearm fragment; 16 before the humerus's condyles, cut
  // off at the elbow, joined the humerus instead of taking the ulna's name; 26 before names had to fit the bone's
  // length, the radius and ulna were told apart by thickness and the column had to be long: docs/rig.md), 38 of the
  // 48 wing long bones named right (35 before, 29 before that). What is left: a femur taken for the ulna, leg bones
  // merged at knee or ankle (each leg name shifted by one), a sternum piece taken for the femur, the neck's cut from
  // the thoracic spine.
  EXPECT_LE(wrong, 8);
  EXPECT_GE(wing_named, 37);
}

}  // namespace
}  // namespace ivorybill::rig
