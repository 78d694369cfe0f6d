// Finding a first scan's bones in a second scan of another pose by registration against its whole bone mask.
#include "rig/pose_tracking.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::rig {
namespace {

constexpr double kPi = 3.14159265358979323846;
const glm::dvec3 pivot(-8.0, 0.3, -0.2);  // the shoulder

// A torso block (label 1) and an arm hanging from it at `pivot` (label 2): a head ball, a shaft, and a knob of radius
// `knob_mm` off the shaft's far end (so that the arm's turn about its own axis shows), turned by `arm` about the pivot.
int scene(const glm::dvec3& p, const RigidTransform& arm, double knob_mm = 3.0) {
  if (p.x >= -32 && p.x <= -13 && std::abs(p.y) <= 10 && std::abs(p.z) <= 8) return 1;
  const glm::dvec3 q = arm.inverse().apply(p);  // in the arm's rest position
  if (glm::length(q - pivot) <= 4.0) return 2;
  const glm::dvec3 d = q - pivot;
  if (d.x >= 0 && d.x <= 30 && d.y * d.y + d.z * d.z <= 2.5 * 2.5) return 2;
  if (glm::length(q - (pivot + glm::dvec3(28, 3.5, 0))) <= knob_mm) return 2;
  return 0;
}

LabelMap grid_of(const std::function<int(const glm::dvec3&)>& f) {
  LabelMap m;
  m.geometry.dims = {90, 90, 90};
  m.geometry.spacing = glm::dvec3(1.0);
  m.geometry.origin = glm::dvec3(-44.5);
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < 90; ++k)
    for (std::int64_t j = 0; j < 90; ++j)
      for (std::int64_t i = 0; i < 90; ++i)
        m.at(i, j, k) = static_cast<std::uint8_t>(f(m.geometry.index_to_physical(glm::dvec3(i, j, k))));
  return m;
}

// The first scan separated: labels as drawn, with the statistics the tracking reads.
BoneSeparationResult first_scan(double knob_mm = 3.0) {
  BoneSeparationResult r;
  r.labels = grid_of([&](const glm::dvec3& p) { return scene(p, RigidTransform{}, knob_mm); });
  const char* names[] = {"sternum", "l_humerus"};
  for (std::uint8_t l = 1; l <= 2; ++l) {
    SeparatedBone b;
    b.label = l;
    b.name = names[l - 1];
    b.bbox_min = {90, 90, 90};
    b.bbox_max = {-1, -1, -1};
    const auto& g = r.labels.geometry;
    for (std::int64_t k = 0; k < 90; ++k)
      for (std::int64_t j = 0; j < 90; ++j)
        for (std::int64_t i = 0; i < 90; ++i)
          if (r.labels.at(i, j, k) == l) {
            b.centroid += g.index_to_physical(glm::dvec3(i, j, k));
            ++b.voxel_count;
            const std::int64_t at[3] = {i, j, k};
            for (int a = 0; a < 3; ++a)
              b.bbox_min[a] = std::min(b.bbox_min[a], at[a]), b.bbox_max[a] = std::max(b.bbox_max[a], at[a]);
          }
    b.centroid /= static_cast<double>(b.voxel_count);
    b.volume_mm3 = static_cast<double>(b.voxel_count);
    r.bones.push_back(b);
  }
  return r;
}

// The arm raised 70 deg and turned 25 deg about its own axis, about the pivot.
RigidTransform arm_motion() {
  const glm::dmat3 r =
      axis_angle_rotation({0, 0, 1}, 70.0 * kPi / 180.0) * axis_angle_rotation({1, 0, 0}, 25.0 * kPi / 180.0);
  return {r, pivot - r * pivot};
}

std::vector<TrackingLink> chain() { return {{{"sternum"}, "", ""}, {{"l_humerus"}, "sternum", "l_shoulder"}}; }

// As the rig stage sets them (1 mm voxels): a rod spins about its axis without moving its surface, so a round
// that moves the points less than a hundredth of a voxel has converged.
PoseTrackingOptions options() {
  PoseTrackingOptions o;
  o.registration = bone_registration_options(1.0, 1.0);
  return o;
}

TEST(PoseTracking, FindsARaisedAndTurnedArmInTheWholeMaskAndLabelsIt) {
  const BoneSeparationResult first = first_scan();
  const RigidTransform truth = arm_motion();
  const LabelMap second = grid_of([&](const glm::dvec3& p) { return scene(p, truth) ? 1 : 0; });
  // The pivot as a geometric fit would give it: 0.6 mm off.
  const PoseTrackingResult r = track_bones(first, second, chain(), {{"l_shoulder", pivot + glm::dvec3(0.4, -0.3, 0.3)}},
                                           default_rigid_with_torso(), options());
  ASSERT_TRUE(r.bones.at("sternum").ok) << r.bones.at("sternum").reason;
  EXPECT_LT(r.bones.at("sternum").registration.rotation_deg, 0.5);
  const TrackedBone& arm = r.bones.at("l_humerus");
  ASSERT_TRUE(arm.ok) << arm.reason;
  const RigidTransform& found = arm.registration.transform;
  const double err_deg = rotation_angle_deg(glm::transpose(truth.rotation) * found.rotation);
  const glm::dvec3 knob = pivot + glm::dvec3(28, 3.5, 0);
  std::printf("arm: rotation error %.2f deg, knob %.2f mm, pivot %.2f mm off; %d starts\n", err_deg,
              glm::length(found.apply(knob) - truth.apply(knob)), glm::length(found.apply(pivot) - truth.apply(pivot)),
              arm.starts);
  EXPECT_LT(err_deg, 3.0);  // the turn about the pivot-knob line is what the knob alone leaves loose
  EXPECT_LT(glm::length(found.apply(knob) - truth.apply(knob)), 0.8);
  EXPECT_LT(glm::length(found.apply(pivot) - truth.apply(pivot)), 0.5);
  // The second scan's arm voxels carry the arm's label.
  std::int64_t arm_voxels = 0, labelled = 0;
  const LabelMap drawn = grid_of([&](const glm::dvec3& p) { return scene(p, truth); });
  for (std::size_t v = 0; v < drawn.voxels.size(); ++v)
    if (drawn.voxels[v] == 2) ++arm_voxels, labelled += r.labels.voxels[v] == 2;
  EXPECT_GT(static_cast<double>(labelled) / static_cast<double>(arm_voxels), 0.95);
}

// A bone whose knob is too small to show its spin (the RMS over turns varies by less than half a voxel) is as round as
// the scan sees it. Hung at a hinge (least_twist) it is given the spin that twists it least: the 70 deg raise without
// the 25 deg turn about its axis that the registration found. A bone with a large knob keeps its measured spin.
TEST(PoseTracking, ARoundBoneAtAHingeTakesTheLeastTwistAndAKnobbedOneKeepsItsSpin) {
  const RigidTransform truth = arm_motion();
  const glm::dmat3 swing = axis_angle_rotation({0, 0, 1}, 70.0 * kPi / 180.0);
  std::vector<TrackingLink> hinge = chain();
  hinge[1].least_twist = true;
  const std::map<std::string, glm::dvec3> pivots = {{"l_shoulder", pivot}};
  {
    const BoneSeparationResult first = first_scan(1.5);
    const LabelMap second = grid_of([&](const glm::dvec3& p) { return scene(p, truth, 1.5) ? 1 : 0; });
    const PoseTrackingResult r = track_bones(first, second, hinge, pivots, default_rigid_with_torso(), options());
    const TrackedBone& rod = r.bones.at("l_humerus");
    ASSERT_TRUE(rod.ok) << rod.reason;
    std::printf("rod: spin contrast %.3f mm, turned %.1f deg\n", rod.spin_contrast_mm, rod.spin_turn_deg);
    EXPECT_FALSE(rod.spin_determined);
    EXPECT_LT(rod.spin_contrast_mm, 0.5);
    // Turned to the least twist (the knobbed arm's spin, below, is kept: exactly 0). How far depends on where the
    // registration left the free spin: 25 deg before its pose was polished on the distance field, 3.5 deg since.
    EXPECT_NE(rod.spin_turn_deg, 0.0);
    const glm::dmat3 relative =
        glm::transpose(r.bones.at("sternum").registration.transform.rotation) * rod.registration.transform.rotation;
    EXPECT_LT(rotation_angle_deg(glm::transpose(swing) * relative), 3.0);
    const glm::dvec3 tip = pivot + glm::dvec3(30, 0, 0);
    EXPECT_LT(glm::length(rod.registration.transform.apply(tip) - truth.apply(tip)), 0.8);
    EXPECT_EQ(rod.to_json()["spin"]["determined"], false);
  }
  const BoneSeparationResult first = first_scan();
  const LabelMap second = grid_of([&](const glm::dvec3& p) { return scene(p, truth) ? 1 : 0; });
  const PoseTrackingResult r = track_bones(first, second, hinge, pivots, default_rigid_with_torso(), options());
  const TrackedBone& arm = r.bones.at("l_humerus");
  ASSERT_TRUE(arm.ok) << arm.reason;
  EXPECT_TRUE(arm.spin_determined) << arm.spin_contrast_mm;
  EXPECT_EQ(arm.spin_turn_deg, 0.0);
  EXPECT_LT(rotation_angle_deg(glm::transpose(truth.rotation) * arm.registration.transform.rotation), 3.0);
}

// A link whose bones are not in the first scan moves its or_else instead, under its own name: the radioulna of a
// forearm in one piece stands for the radius and ulna. Here the arm stands in for a missing pair.
TEST(PoseTracking, ALinkMovesItsOrElseWhenItsBonesAreMissing) {
  const BoneSeparationResult first = first_scan();
  const RigidTransform truth = arm_motion();
  const LabelMap second = grid_of([&](const glm::dvec3& p) { return scene(p, truth) ? 1 : 0; });
  const std::vector<TrackingLink> c = {{{"sternum"}, "", ""},
                                       {{"l_radius", "l_ulna"}, "sternum", "l_shoulder", false, {"l_humerus"}}};
  const PoseTrackingResult r =
      track_bones(first, second, c, {{"l_shoulder", pivot}}, default_rigid_with_torso(), options());
  const TrackedBone& arm = r.bones.at("l_radius+l_ulna");
  ASSERT_TRUE(arm.ok) << arm.reason;
  EXPECT_EQ(arm.moved, std::vector<std::string>{"l_humerus"});
  EXPECT_EQ(arm.to_json()["moved"], nlohmann::json::array({"l_humerus"}));
  EXPECT_LT(rotation_angle_deg(glm::transpose(truth.rotation) * arm.registration.transform.rotation), 3.0);
  // Neither the bones nor the or_else: the first missing bone is named.
  const std::vector<TrackingLink> neither = {{{"sternum"}, "", ""},
                                             {{"l_radius", "l_ulna"}, "sternum", "l_shoulder", false, {"l_radioulna"}}};
  const PoseTrackingResult n = track_bones(first, second, neither, {}, default_rigid_with_torso(), options());
  EXPECT_EQ(n.bones.at("l_radius+l_ulna").reason, "l_radius not found in the first scan");
}

TEST(PoseTrackingBadInput, AMissingBoneAndAParentOutOfOrderAreNamed) {
  const BoneSeparationResult first = first_scan();
  const LabelMap second = grid_of([](const glm::dvec3& p) { return scene(p, arm_motion()) ? 1 : 0; });
  auto c = chain();
  c.push_back({{"l_radius", "l_ulna"}, "l_humerus", "l_elbow"});
  c.push_back({{"l_carpometacarpus"}, "l_radius+l_ulna", "l_wrist"});
  const PoseTrackingResult r = track_bones(first, second, c, {}, default_rigid_with_torso(), options());
  EXPECT_EQ(r.bones.at("l_radius+l_ulna").reason, "l_radius not found in the first scan");
  EXPECT_EQ(r.bones.at("l_carpometacarpus").reason, "l_carpometacarpus not found in the first scan");
  EXPECT_TRUE(r.bones.at("l_humerus").ok)
      << r.bones.at("l_humerus").reason;  // no pivot: the arm's point nearest the torso
  const PoseTrackingResult orphan =
      track_bones(first, second, {{{"l_ulna"}, "", ""}, {{"l_humerus"}, "l_ulna", "l_shoulder"}}, {}, {}, options());
  EXPECT_EQ(orphan.bones.at("l_humerus").reason, "its parent l_ulna was not found in the second scan");
  std::vector<TrackingLink> reversed = {chain()[1], chain()[0]};
  try {
    track_bones(first, second, reversed, {}, {}, options());
    FAIL() << "a parent after its child was accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("l_humerus hangs from sternum, which comes later"), std::string::npos)
        << e.what();
  }
  PoseTrackingOptions bad;
  bad.spins = 0;
  EXPECT_THROW(track_bones(first, second, chain(), {}, default_rigid_with_torso(), bad), ConfigError);
  bad = options();
  bad.min_spin_contrast_voxels = -1.0;
  EXPECT_THROW(track_bones(first, second, chain(), {}, default_rigid_with_torso(), bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::rig
