// The wing chain's forward kinematics and the change of basis between the literature's body-frame angles and
// the rig's local angles.
#include "motion/wing_chain.h"

#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "motion/body_angles.h"
#include "motion/rig_pose.h"
#include "wing_rig_fixture.h"

namespace ivorybill::motion {
namespace {

TEST(WingChain, ZeroAnglesGiveTheRestPose) {
  const rig::Rig r = testing::bird_rig();
  for (rig::Side side : {rig::Side::left, rig::Side::right}) {
    const WingChain chain(r, side);
    const auto w = chain.world(WingAngles{});
    for (int j = 0; j < kWingJointCount; ++j) {
      const rig::RigJoint& rj = r.joint(chain.joint_name(static_cast<WingJoint>(j)));
      for (int c = 0; c < 4; ++c)
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(w[j][c][k], rj.rest_world[c][k], 1e-12) << rj.name;
    }
    EXPECT_NEAR(chain.humerus_length(),
                glm::length(r.joint(chain.prefix() + "elbow").centre - r.joint(chain.prefix() + "shoulder").centre),
                1e-12);
  }
}

TEST(WingChain, TurnsFollowTheRigConventions) {
  const rig::Rig r = testing::bird_rig();
  const WingChain chain(r, rig::Side::left);
  const rig::RigJoint& sh = r.joint("l_shoulder");
  const double len = chain.humerus_length();
  WingAngles a{};
  a[static_cast<int>(WingDof::shoulder_y)] = 30.0;  // positive Y depresses: X toward -Z
  glm::dvec3 d = glm::normalize(chain.point(a, WingPoint::elbow) - sh.centre);
  EXPECT_NEAR(glm::dot(d, -sh.z_axis()), std::sin(30.0 * M_PI / 180.0), 1e-12);
  // The shoulder's turns change the body-frame elevation and protraction by exactly the turn: positive Y
  // depresses, positive Z (about the body's dorsal axis) retracts the left wing.
  const BodyWingAngles rest = body_angles_from_rig(chain, r.axes, WingAngles{});
  a = {};
  a[static_cast<int>(WingDof::shoulder_z)] = 30.0;
  a[static_cast<int>(WingDof::shoulder_y)] = -25.0;
  const BodyWingAngles turned = body_angles_from_rig(chain, r.axes, a);
  EXPECT_NEAR(turned.protraction_deg, rest.protraction_deg - 30.0, 1e-9);
  EXPECT_NEAR(turned.elevation_deg, rest.elevation_deg + 25.0, 1e-9);
  EXPECT_NEAR(glm::length(chain.point(a, WingPoint::elbow) - sh.centre), len, 1e-12);
  // A long-axis turn moves the wrist but not the elbow; the shoulder offset moves every point by itself.
  a = {};
  a[static_cast<int>(WingDof::arm_turn_x)] = 40.0;
  EXPECT_NEAR(glm::length(chain.point(a, WingPoint::elbow) - r.joint("l_elbow").centre), 0.0, 1e-12);
  EXPECT_GT(glm::length(chain.point(a, WingPoint::wrist) - r.joint("l_wrist").centre), 5.0);
  const glm::dvec3 off(1.0, -2.0, 0.5);
  EXPECT_NEAR(glm::length(chain.point(a, WingPoint::wingtip, off) - chain.point(a, WingPoint::wingtip) - off), 0.0,
              1e-12);
}

TEST(WingChain, AMissingJointIsNamed) {
  rig::Rig r = testing::bird_rig();
  r.joints.erase(r.joints.begin() + r.index("l_wingtip"));
  try {
    WingChain chain(r, rig::Side::left);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("'l_wingtip'"), std::string::npos) << e.what();
  }
  const WingChain without_tip(r, rig::Side::left, /*need_wingtip=*/false);
  EXPECT_FALSE(without_tip.has_wingtip());
  EXPECT_THROW(without_tip.point(WingAngles{}, WingPoint::wingtip), InvalidInputError);
}

TEST(BodyAngles, RoundTripThroughTheRigIsExact) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> elev(-30, 85), prot(-60, 55), rot(-60, 60), elbow(35, 150), wrist(40, 170);
  for (bool spread : {false, true}) {
    const rig::Rig r = testing::bird_rig(spread);
    for (rig::Side side : {rig::Side::left, rig::Side::right}) {
      const WingChain chain(r, side);
      for (int i = 0; i < 50; ++i) {
        const BodyWingAngles b{elev(rng), prot(rng), rot(rng), elbow(rng), wrist(rng)};
        const WingAngles a = rig_angles_from_body(chain, r.axes, b);
        const BodyWingAngles back = body_angles_from_rig(chain, r.axes, a);
        EXPECT_NEAR(back.elevation_deg, b.elevation_deg, 1e-9);
        EXPECT_NEAR(back.protraction_deg, b.protraction_deg, 1e-9);
        EXPECT_NEAR(back.rotation_deg, b.rotation_deg, 1e-9);
        EXPECT_NEAR(back.elbow_included_deg, b.elbow_included_deg, 1e-9);
        EXPECT_NEAR(back.wrist_included_deg, b.wrist_included_deg, 1e-9);
      }
    }
  }
}

TEST(BodyAngles, TheRestPoseMeasuresAsItsOwnAngles) {
  const rig::Rig r = testing::bird_rig(true);
  const WingChain left(r, rig::Side::left), right(r, rig::Side::right);
  const BodyWingAngles bl = body_angles_from_rig(left, r.axes, WingAngles{});
  const BodyWingAngles br = body_angles_from_rig(right, r.axes, WingAngles{});
  // The spread fixture is symmetric: both wings measure alike, and its humerus points 10 deg behind lateral.
  EXPECT_NEAR(bl.protraction_deg, br.protraction_deg, 1e-9);
  EXPECT_NEAR(bl.rotation_deg, br.rotation_deg, 1e-9);
  EXPECT_NEAR(bl.protraction_deg, std::atan2(-10.0, 57.0) * 180.0 / M_PI, 0.1);
  const WingAngles back = rig_angles_from_body(left, r.axes, bl);
  for (double v : back) EXPECT_NEAR(v, 0.0, 1e-9);
}

}  // namespace
}  // namespace ivorybill::motion

namespace ivorybill::motion {
namespace {

TEST(RigPose, TheWholeRigPosedAgreesWithTheWingChain) {
  const rig::Rig r = testing::bird_rig(true);
  const WingChain left(r, rig::Side::left);
  const WingAngles a{-40.0, 20.0, 25.0, 15.0, -3.0, -30.0, 5.0};
  const glm::dvec3 offset(0.0, 1.5, -0.5);
  RigPose pose;
  add_wing_pose(r, left, a, offset, GirdleOptions::Coracoid::swing, pose);
  const std::vector<glm::dmat4> world = pose_rig(r, pose);
  const auto chain_world = left.world(a, offset);
  for (int j = 0; j < kWingJointCount; ++j) {
    const glm::dmat4& w = world[static_cast<std::size_t>(r.index(left.joint_name(static_cast<WingJoint>(j))))];
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(w[c][k], chain_world[j][c][k], 1e-9);
  }
  // The coracoid (and a scapula) turn about their fixed ends to aim at the moved shoulder; they stay rigid.
  const glm::dvec3 moved = r.joint("l_shoulder").centre + offset;
  for (const char* girdle : {"l_coracoid", "l_scapula"}) {
    if (r.index(girdle) < 0) continue;  // the fixture's rig has no scapula
    const rig::RigJoint& g = r.joint(girdle);
    const glm::dmat4& w = world[static_cast<std::size_t>(r.index(girdle))];
    EXPECT_NEAR(glm::length(glm::dvec3(w[3]) - g.centre), 0.0, 1e-9) << girdle;
    const glm::dvec3 aim_rest = glm::normalize(r.joint("l_shoulder").centre - g.centre);
    const glm::dvec3 aim_local = glm::transpose(glm::dmat3(g.rest_world)) * aim_rest;
    EXPECT_NEAR(glm::length(glm::dmat3(w) * aim_local - glm::normalize(moved - g.centre)), 0.0, 1e-9) << girdle;
    EXPECT_NEAR(glm::determinant(glm::dmat3(w)), 1.0, 1e-9) << girdle;
  }
  // The radius follows the elbow; the right wing and the body stay at rest.
  const glm::dmat4 radius = world[static_cast<std::size_t>(r.index("l_radius"))];
  EXPECT_NEAR(glm::length(glm::dvec3(radius[3]) - glm::dvec3(chain_world[2][3])), 0.0, 1e-9);
  for (const char* name : {"r_wrist", "root", "head"})
    EXPECT_NEAR(glm::length(glm::dvec3(world[static_cast<std::size_t>(r.index(name))][3]) - r.joint(name).centre), 0.0,
                1e-9);
}

// The girdle swings the shoulder on its coracoid: outward by the asked amount, the strut's length kept, the rest
// of the way toward the sternum; without a coracoid (or along the strut) it is a plain translation.
TEST(RigPose, TheGirdleSwingsTheShoulderOnItsCoracoid) {
  constexpr auto kSwing = GirdleOptions::Coracoid::swing;
  const rig::Rig r = testing::bird_rig(true);
  const WingChain left(r, rig::Side::left);
  const glm::dvec3 outward = r.axes.left, foot = r.joint("l_coracoid").centre, head = r.joint("l_shoulder").centre;
  const glm::dvec3 d = girdle_shoulder_offset(r, left, 4.0, outward, kSwing);
  EXPECT_NEAR(glm::dot(d, outward), 4.0, 1e-9);
  EXPECT_NEAR(glm::length(head + d - foot), glm::length(head - foot), 1e-9);
  EXPECT_GT(glm::length(d), 4.0);  // the swing also carries the shoulder toward the foot
  EXPECT_NEAR(glm::length(girdle_shoulder_offset(r, left, 0.0, outward, kSwing)), 0.0, 1e-12);
  // Far beyond the strut's reach the swing stops at 80 deg off the plane normal to outward.
  const glm::dvec3 far = girdle_shoulder_offset(r, left, 1e4, outward, kSwing);
  EXPECT_NEAR(glm::dot(glm::normalize(head + far - foot), outward), std::sin(80.0 * M_PI / 180.0), 1e-9);
  // Posed with the swung offset the shoulder lands where the chain puts it, with no extra shift.
  RigPose pose;
  add_wing_pose(r, left, WingAngles{}, d, GirdleOptions::Coracoid::swing, pose);
  const std::vector<glm::dmat4> world = pose_rig(r, pose);
  EXPECT_NEAR(glm::length(glm::dvec3(world[static_cast<std::size_t>(r.index("l_shoulder"))][3]) - (head + d)), 0.0,
              1e-9);
}

}  // namespace
}  // namespace ivorybill::motion
