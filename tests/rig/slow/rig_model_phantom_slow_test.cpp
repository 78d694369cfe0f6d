// The rig model on the phantom's truth joints (tiny preset, both poses): every input name the rig table
// uses exists in the phantom, frames are orthonormal and right-handed with X toward the aim, the toes have
// the Ivory-billed arrangement, mirroring the right side through the specimen's sagittal plane reproduces
// the (symmetric) left side, and rig.json round-trips exactly.
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "phantom/phantom.h"
#include "rig/rig_model.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

dvec3 vec(const nlohmann::json& v) { return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()}; }

struct PhantomRig {
  std::map<std::string, dvec3> centres;
  SpecimenAxes axes;
  Rig rig;
};

PhantomRig make(phantom::Pose pose) {
  phantom::PhantomOptions o;
  o.preset = phantom::Preset::tiny;
  o.pose = pose;
  const phantom::Phantom ph = phantom::make_phantom(o);
  PhantomRig r;
  for (const auto& j : ph.truth.at("joints")) r.centres[j.at("name").get<std::string>()] = vec(j.at("centre_mm"));
  r.axes.anterior = vec(ph.truth.at("axes").at("anterior"));
  r.axes.left = vec(ph.truth.at("axes").at("left"));
  r.axes.dorsal = vec(ph.truth.at("axes").at("dorsal"));
  r.rig = build_rig(r.centres, r.axes);
  return r;
}

class RigModelPhantom : public ::testing::TestWithParam<phantom::Pose> {};

TEST_P(RigModelPhantom, BuildsFromTruth) {
  const PhantomRig p = make(GetParam());
  const Rig& rig = p.rig;
  for (const auto& w : rig.warnings) std::printf("warning: %s\n", w.c_str());
  // Every joint of the table is present (all phantom names found, optional end sites included).
  for (const std::string n : {"root",
                              "sacrum",
                              "pygostyle",
                              "tail_tip",
                              "neck_1",
                              "neck_5",
                              "head",
                              "bill_tip",
                              "furcula",
                              "l_coracoid",
                              "r_scapula",
                              "l_shoulder",
                              "l_arm_turn",
                              "l_elbow",
                              "l_ulna",
                              "l_radius",
                              "l_olecranon",
                              "l_wrist",
                              "l_carpometacarpus",
                              "l_major_digit",
                              "l_wingtip",
                              "l_alula",
                              "l_alula_tip",
                              "r_hip",
                              "r_knee",
                              "r_ankle",
                              "r_foot",
                              "r_toe_1",
                              "r_toe_4_tip"})
    EXPECT_GE(rig.index(n), 0) << n;
  EXPECT_EQ(rig.joint("l_shoulder").parent, "l_coracoid");
  for (const RigJoint& j : rig.joints) {
    const dvec3 x = j.x_axis(), y = j.y_axis(), z = j.z_axis();
    EXPECT_NEAR(glm::dot(x, x), 1.0, 1e-12) << j.name;
    EXPECT_NEAR(glm::dot(z, z), 1.0, 1e-12) << j.name;
    EXPECT_NEAR(glm::dot(x, z), 0.0, 1e-12) << j.name;
    EXPECT_NEAR(glm::length(glm::cross(z, x) - y), 0.0, 1e-12) << j.name;
    if (!j.aim.empty()) {
      EXPECT_NEAR(glm::length(x - glm::normalize(rig.joint(j.aim).centre - j.centre)), 0.0, 1e-9) << j.name;
    }
  }
  for (const std::string s : {"l_", "r_"}) {
    const dvec3 lateral = s == "l_" ? p.axes.left : -p.axes.left;
    EXPECT_GT(glm::dot(rig.joint(s + "toe_1").x_axis(), lateral), 0.8) << s;  // hallux nearly lateral
    for (int k = 2; k <= 4; ++k)
      EXPECT_GT(glm::dot(rig.joint(s + "toe_" + std::to_string(k)).x_axis(), p.axes.anterior), 0.7);
  }

  // The phantom is left-right symmetric (body frame y -> -y): mirroring right onto left through the
  // sagittal plane reproduces the left side.
  const Plane sagittal{p.axes.left, p.centres.at("root")};
  const Rig m = mirror_rig_side(rig, sagittal, Side::right);
  const RigJoint& a = m.joint("l_shoulder");
  const RigJoint& r = rig.joint("r_shoulder");
  EXPECT_NEAR(glm::length(a.centre - sagittal.reflect(r.centre)), 0.0, 1e-9);
  const auto refl = [&](const dvec3& v) { return v - 2.0 * glm::dot(v, sagittal.normal) * sagittal.normal; };
  EXPECT_NEAR(glm::length(a.x_axis() - refl(r.x_axis())), 0.0, 1e-9);
  EXPECT_NEAR(glm::length(a.z_axis() - refl(r.z_axis())), 0.0, 1e-9);
  for (const RigJoint& j : m.joints) {
    if (j.name.rfind("l_", 0) != 0) continue;
    const RigJoint& orig = rig.joint(j.name);
    EXPECT_NEAR(glm::length(j.centre - orig.centre), 0.0, 1e-6) << j.name;
    EXPECT_NEAR(glm::length(j.x_axis() - orig.x_axis()), 0.0, 1e-6) << j.name;
    for (int ax = 0; ax < 3; ++ax) EXPECT_NEAR(j.limits_deg[ax].min_deg, orig.limits_deg[ax].min_deg, 1e-4) << j.name;
  }

  const nlohmann::json js = rig_to_json(rig);
  const Rig back = rig_from_json(nlohmann::json::parse(js.dump()));
  ASSERT_EQ(back.joints.size(), rig.joints.size());
  for (std::size_t i = 0; i < rig.joints.size(); ++i)
    EXPECT_TRUE(back.joints[i] == rig.joints[i]) << rig.joints[i].name;
}

INSTANTIATE_TEST_SUITE_P(Poses, RigModelPhantom, ::testing::Values(phantom::Pose::tucked, phantom::Pose::spread));

}  // namespace
}  // namespace ivorybill::rig
