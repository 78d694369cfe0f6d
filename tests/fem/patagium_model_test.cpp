// The patagium's FEM model on a synthetic wing: a flat triangular membrane (shoulder, elbow, wrist) whose inner
// edges lie 3 mm off the humerus and forearm axes, as the CT's fold ends where the arm's flesh thickens. The
// attachments follow the axes, no tetrahedron reaches two bones, the leading edge runs in front, the ligament's
// ends and middle are tagged, and the last load step moves every attachment by its bone's rigid motion.
#include "fem/patagium_model.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "fem/membrane_sheet.h"
#include "fem/pose_prediction.h"
#include "fem/tet_meshing.h"

namespace ivorybill::fem {
namespace {

// The wing in the xy plane: shoulder at the origin, elbow behind it, wrist out along x; the membrane is the
// triangle pulled 3 mm in from the humerus and the forearm.
const WingJointCentres kRest{{0, 0, 0}, {20, -25, 0}, {45, 0, 0}, {65, 0, 0}};

const FemModel& membrane() {
  static const FemModel mesh = [] {
    std::vector<glm::dvec3> voxels;
    for (double x = 0; x <= 45; x += 1.0)
      for (double y = -25; y <= 4; y += 1.0) {
        const glm::dvec3 p(x, y, 0);
        // Inside the triangle, 3 mm in from the arm edges (shoulder-elbow, elbow-wrist), up to 2 mm past the
        // shoulder-wrist line.
        const auto side = [&](const glm::dvec3& a, const glm::dvec3& b) {
          const glm::dvec3 d = glm::normalize(b - a);
          return glm::cross(d, p - a).z;  // > 0 left of a -> b
        };
        if (side(kRest.shoulder, kRest.elbow) > 3.0 && side(kRest.elbow, kRest.wrist) > 3.0 && y <= 2.0)
          voxels.push_back(p);
      }
    MembraneSheetOptions o;
    o.thickness_mm = 1.0;
    o.edge_mm = 1.5;
    const MembraneSheet s = membrane_sheet(voxels, {0, 0, 1}, o);
    TetMeshOptions mo;
    mo.max_radius_edge = 2.0;
    return tetrahedralize_surface(s.surface, {}, mo, s.interior_triangles).model;
  }();
  return mesh;
}

// The elbow opened: the forearm turned 40 degrees about the elbow in the wing's plane, the hand with it.
WingJointCentres opened() {
  const double a = 40.0 * M_PI / 180.0;
  const auto turn = [&](const glm::dvec3& p) {
    const glm::dvec3 d = p - kRest.elbow;
    return kRest.elbow + glm::dvec3(std::cos(a) * d.x + std::sin(a) * d.y, -std::sin(a) * d.x + std::cos(a) * d.y, 0);
  };
  return {kRest.shoulder, kRest.elbow, turn(kRest.wrist), turn(kRest.digit)};
}

const NodeSet& set_named(const FemModel& m, const std::string& name) {
  for (const NodeSet& s : m.node_sets)
    if (s.name == name) return s;
  throw std::runtime_error("no node set " + name);
}

TEST(PatagiumModel, AttachmentsLeadingEdgeLigamentAndRigidBoneLoads) {
  const PatagiumModel pm = patagium_model(membrane(), kRest, opened());
  std::printf("[ patagium model ] %s\n", pm.to_json().dump().c_str());
  // The humerus and the forearm hold the membrane; the hand's axis starts at the wrist, by the membrane's corner.
  ASSERT_GE(pm.attached.size(), 2u);
  EXPECT_EQ(pm.attached[0], "HUMERUS");
  EXPECT_EQ(pm.attached[1], "FOREARM");
  EXPECT_NEAR(pm.max_rotation_deg, 40.0, 1e-9);
  EXPECT_EQ(pm.model.steps.size(), 3u);  // 40 degrees in steps of at most 15

  const auto axis_distance = [](const glm::dvec3& x, const glm::dvec3& a, const glm::dvec3& b) {
    const double t = std::clamp(glm::dot(x - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
    return glm::length(x - (a + t * (b - a)));
  };
  std::vector<int> bone_of(pm.model.nodes.size(), -1);
  for (int bone = 0; bone < 2; ++bone) {
    const glm::dvec3 a = bone == 0 ? kRest.shoulder : kRest.elbow, b = bone == 0 ? kRest.elbow : kRest.wrist;
    double closest = 1e300;
    for (const glm::dvec3& x : pm.model.nodes) closest = std::min(closest, axis_distance(x, a, b));
    EXPECT_NEAR(closest, 3.0, 0.7);  // the membrane's inner edge, 3 mm off the axis up to the voxel outline
    const std::vector<std::int32_t>& leading = set_named(pm.model, "LEADING_EDGE").nodes;
    for (std::int32_t n : set_named(pm.model, pm.attached[static_cast<std::size_t>(bone)]).nodes) {
      bone_of[static_cast<std::size_t>(n)] = bone;
      // The ligament's insertions (the leading edge's ends) are attached wherever they lie; the rest within the band.
      if (std::find(leading.begin(), leading.end(), n) != leading.end()) continue;
      EXPECT_LE(axis_distance(pm.model.nodes[static_cast<std::size_t>(n)], a, b), closest + 1.5 + 1e-9);
    }
  }
  int mixed = 0;
  for (const Tet4& t : pm.model.tets) {
    std::set<int> bones;
    for (std::int32_t n : t)
      if (bone_of[static_cast<std::size_t>(n)] >= 0) bones.insert(bone_of[static_cast<std::size_t>(n)]);
    mixed += bones.size() > 1;
  }
  EXPECT_EQ(mixed, 0);

  const NodeSet& leading = set_named(pm.model, "LEADING_EDGE");
  ASSERT_FALSE(leading.nodes.empty());
  // The chord's ends are the ligament's insertions: on the humerus at the shoulder, on the forearm at the wrist.
  EXPECT_EQ(bone_of[static_cast<std::size_t>(pm.chord_start)], 0);
  EXPECT_EQ(bone_of[static_cast<std::size_t>(pm.chord_end)], 1);
  for (std::int32_t n : leading.nodes) EXPECT_GT(pm.model.nodes[static_cast<std::size_t>(n)].y, 0.0);  // in front
  std::map<std::string, std::size_t> elements;
  for (const ElementSet& s : pm.model.element_sets) elements[s.name] = s.elements.size();
  EXPECT_GT(elements["LIG_COLLAGEN"], 0u);
  EXPECT_GT(elements["LIG_ELASTIC"], 0u);
  EXPECT_GT(elements["SKIN"], elements["LIG_COLLAGEN"] + elements["LIG_ELASTIC"]);

  // The last step: the humerus stays, every forearm node turned 40 degrees about the elbow.
  const LoadStep& last = pm.model.steps.back();
  for (const glm::dvec3& u : last.displacement_mm.at("HUMERUS")) EXPECT_LT(glm::length(u), 1e-12);
  const NodeSet& forearm = set_named(pm.model, "FOREARM");
  const double a = 40.0 * M_PI / 180.0;
  for (std::size_t k = 0; k < forearm.nodes.size(); ++k) {
    const glm::dvec3 x = pm.model.nodes[static_cast<std::size_t>(forearm.nodes[k])], d = x - kRest.elbow;
    const glm::dvec3 expected =
        kRest.elbow + glm::dvec3(std::cos(a) * d.x + std::sin(a) * d.y, -std::sin(a) * d.x + std::cos(a) * d.y, d.z);
    EXPECT_LT(glm::length(x + last.displacement_mm.at("FOREARM")[k] - expected), 1e-9);
  }
  // The middle step lies on the arc, not the chord: its nodes keep their distance to the elbow.
  const LoadStep& middle = pm.model.steps[1];
  for (std::size_t k = 0; k < forearm.nodes.size(); ++k) {
    const glm::dvec3 x = pm.model.nodes[static_cast<std::size_t>(forearm.nodes[k])];
    EXPECT_NEAR(glm::length(x + middle.displacement_mm.at("FOREARM")[k] - kRest.elbow), glm::length(x - kRest.elbow),
                1e-9);
  }
}

// The whole wing turned 140 degrees about an axis through the shoulder while the elbow opens 40 degrees: at every
// load step the humerus and the forearm still meet at the elbow (each bone's motion, fitted to its nodes' targets,
// carries the elbow to the same point), though each bone turns through a large arc of its own.
TEST(PatagiumModel, TheWingStaysJointedAtEveryLoadStep) {
  const glm::dvec3 axis = glm::normalize(glm::dvec3(0.3, 1.0, 0.5));
  const double a = 140.0 * M_PI / 180.0;
  const auto turn = [&](const glm::dvec3& p) {  // Rodrigues, about `axis` through the shoulder (the origin)
    return std::cos(a) * p + std::sin(a) * glm::cross(axis, p) + (1.0 - std::cos(a)) * glm::dot(axis, p) * axis;
  };
  const WingJointCentres o = opened();
  const WingJointCentres moved{turn(o.shoulder), turn(o.elbow), turn(o.wrist), turn(o.digit)};
  const PatagiumModel pm = patagium_model(membrane(), kRest, moved);
  EXPECT_NEAR(pm.max_rotation_deg, 140.0, 1e-6);
  EXPECT_EQ(pm.model.steps.size(), 10u);  // 140 degrees in steps of at most 15
  FemModel with_elbow = pm.model;
  with_elbow.nodes.push_back(kRest.elbow);
  for (const LoadStep& step : pm.model.steps) {
    const auto elbow_by = [&](const std::string& bone) {
      const LoadStep one{step.name, {{bone, step.displacement_mm.at(bone)}}};
      return rigidly_carried_nodes(with_elbow, one).back();
    };
    EXPECT_LT(glm::length(elbow_by("HUMERUS") - elbow_by("FOREARM")), 1e-9) << step.name;
  }
  const LoadStep last{"last", {{"FOREARM", pm.model.steps.back().displacement_mm.at("FOREARM")}}};
  FemModel at_wrist = pm.model;
  at_wrist.nodes.push_back(kRest.wrist);
  EXPECT_LT(glm::length(rigidly_carried_nodes(at_wrist, last).back() - moved.wrist), 1e-9);
}

TEST(PatagiumModel, RefusesAMembraneFarFromTheBonesCoincidentJointsAndBadOptions) {
  WingJointCentres far = kRest;
  for (glm::dvec3* p : {&far.shoulder, &far.elbow, &far.wrist, &far.digit}) p->z += 50.0;
  try {
    patagium_model(membrane(), far, far);
    FAIL() << "a membrane 50 mm from the bones was attached";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("fewer than two bones"));
  }
  WingJointCentres collapsed = kRest;
  collapsed.elbow = collapsed.shoulder;
  EXPECT_THROW(patagium_model(membrane(), collapsed, kRest), InvalidInputError);
  PatagiumModelOptions bad;
  bad.max_step_deg = 0.0;
  EXPECT_THROW(patagium_model(membrane(), kRest, opened(), bad), ConfigError);
  bad = {};
  bad.materials.skin.c10_mpa = 0.0;
  EXPECT_THROW(patagium_model(membrane(), kRest, opened(), bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::fem
