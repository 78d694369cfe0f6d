// The sample phantom's right-wing patagium model, built from CT the way the patagium stage builds it, with the
// true joint centres: the fold found in the tucked scan, its slab meshed by TetGen, the attachments moved to the
// spread pose's joint centres. Shared by tests/fem/patagium_fem_slow_test.cpp and
// tests/bench/patagium_solve_bench.cpp, so that the benchmark times the very model the test checks.
#pragma once

#include <chrono>

#include "fem/membrane_sheet.h"
#include "fem/patagium_model.h"
#include "fem/patagium_voxels.h"
#include "fem/tet_meshing.h"
#include "phantom/phantom.h"

namespace ivorybill::fem::testing {

// One pose of the sample phantom: its CT, its truth, skin and bone masks by fixed HU levels, the right wing's
// true joint centres.
struct SamplePose {
  phantom::Phantom p;
  phantom::SpecimenTruth truth;
  LabelMap skin, bone;
  WingJointCentres joints;
};

inline SamplePose make_sample_pose(phantom::Pose pose) {
  phantom::PhantomOptions o;
  o.preset = phantom::Preset::sample;
  o.pose = pose;
  SamplePose s{phantom::make_phantom(o), {}, {}, {}, {}};
  s.truth = phantom::SpecimenTruth::from_json(s.p.truth);
  s.skin.geometry = s.bone.geometry = s.p.ct.geometry;
  for (std::int16_t v : s.p.ct.voxels) {
    s.skin.voxels.push_back(v > -470 ? 1 : 0);
    s.bone.voxels.push_back(v > 500 ? 1 : 0);
  }
  s.joints = {s.truth.joint_centre("r_shoulder"), s.truth.joint_centre("r_elbow"), s.truth.joint_centre("r_wrist"),
              s.truth.joint_centre("r_digit")};
  return s;
}

inline PatagiumVoxels right_fold(const SamplePose& s) {
  return patagium_voxels(s.p.ct, s.skin, s.bone, "r", s.joints.shoulder, s.joints.elbow, s.joints.wrist);
}

struct SampleWingModel {
  PatagiumVoxels fold;
  MembraneSheet sheet;
  TetMeshResult mesh;
  double mesh_seconds = 0.0;  // TetGen's call, wall time
  PatagiumModel model;        // tucked -> spread, in load steps of at most 15 degrees
};

// The fold of `rest`'s scan, meshed at an edge of two thicknesses (the coarse end of one to two, which keeps
// the solves short) with a radius-edge bound of 2, its attachments moved to `moved`'s joint centres.
inline SampleWingModel sample_right_wing_model(const SamplePose& rest, const SamplePose& moved) {
  SampleWingModel w;
  w.fold = right_fold(rest);
  MembraneSheetOptions so;
  so.thickness_mm = w.fold.median_thickness_mm;
  so.edge_mm = 2.0 * so.thickness_mm;
  so.cell_mm = rest.p.ct.geometry.spacing.x;
  w.sheet = membrane_sheet(
      w.fold.centres_mm, glm::cross(rest.joints.elbow - rest.joints.shoulder, rest.joints.wrist - rest.joints.shoulder),
      so);
  TetMeshOptions mo;
  mo.max_radius_edge = 2.0;
  const auto t0 = std::chrono::steady_clock::now();
  w.mesh = tetrahedralize_surface(w.sheet.surface, {}, mo, w.sheet.interior_triangles);
  w.mesh_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  w.model = patagium_model(w.mesh.model, rest.joints, moved.joints);
  return w;
}

}  // namespace ivorybill::fem::testing
