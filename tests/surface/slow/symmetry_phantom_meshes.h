// The phantom's skin and skeleton as surfaces for the symmetry tests, and asymmetric variants of them: one
// wing posed differently (its vertices turned rigidly about the shoulder joint) or lost (damage). The
// surfaces are isosurfaces of the true signed distances sampled on the scan grid (the CT pipeline is
// tested elsewhere), so the keel's 4 deg yaw is the only asymmetry of the unchanged phantom.
#pragma once

#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "core/plane.h"
#include "core/tri_mesh.h"
#include "phantom/phantom.h"
#include "surface/isosurface.h"
#include "surface/surface_distance.h"

namespace ivorybill::surface::testing {

// HU-like field 1000 tanh(-sdf / voxel): the 0 HU isosurface is the true surface.
template <class Sdf>
Volume sdf_field(const ImageGeometry& g, const Sdf& sdf, double voxel_mm) {
  Volume v;
  v.geometry = g;
  v.voxels.resize(static_cast<std::size_t>(g.voxel_count()));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, g.dims[2]), [&](const tbb::blocked_range<std::int64_t>& r) {
    for (std::int64_t k = r.begin(); k != r.end(); ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i)
          v.at(i, j, k) = static_cast<std::int16_t>(
              std::lround(1000.0 * std::tanh(-sdf(g.index_to_physical(glm::dvec3(i, j, k))) / voxel_mm)));
  });
  return v;
}

inline glm::dvec3 axis_of(const nlohmann::json& truth, const char* name) {
  const auto& a = truth.at("axes").at(name);
  return glm::normalize(glm::dvec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>()));
}

struct PhantomSurfaces {
  TriMesh skin, bone;
  double voxel_mm = 1.0;
  Plane truth_plane;  // the body frame's y = 0 plane: normal axes.left, through the root joint
  glm::dvec3 anterior{0.0}, left{0.0}, dorsal{0.0};
  glm::dvec3 left_shoulder{0.0};
};

inline PhantomSurfaces phantom_surfaces(phantom::Preset preset, phantom::Pose pose) {
  phantom::PhantomOptions po;
  po.preset = preset;
  po.pose = pose;
  const phantom::Phantom ph = phantom::make_phantom(po);
  const auto truth = phantom::SpecimenTruth::from_json(ph.truth);
  const ImageGeometry& g = ph.ct.geometry;
  PhantomSurfaces s;
  s.voxel_mm = distance_voxel_size_mm(g);
  IsosurfaceOptions iso;
  iso.isovalue_hu = 0.0;
  s.skin = extract_isosurface(sdf_field(
                                  g, [&](const glm::dvec3& p) { return truth.skin_signed_distance(p); }, s.voxel_mm),
                              iso);
  s.bone = extract_isosurface(sdf_field(
                                  g, [&](const glm::dvec3& p) { return truth.bone_signed_distance(p); }, s.voxel_mm),
                              iso);
  s.anterior = axis_of(ph.truth, "anterior");
  s.left = axis_of(ph.truth, "left");
  s.dorsal = axis_of(ph.truth, "dorsal");
  s.truth_plane = {s.left, truth.joint_centre("root")};
  s.left_shoulder = truth.joint_centre("l_shoulder");
  return s;
}

// The part of a surface lateral of the left shoulder joint along `left`: the left wing.
inline bool in_left_wing(const glm::dvec3& v, const glm::dvec3& shoulder, const glm::dvec3& left) {
  return glm::dot(v - shoulder, left) > 0.0;
}

// The left wing turned rigidly by angle_deg about `axis` through the shoulder joint.
inline TriMesh wing_turned(const TriMesh& mesh, const glm::dvec3& shoulder, const glm::dvec3& left,
                           const glm::dvec3& axis, double angle_deg) {
  const glm::dmat3 turn = glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(angle_deg), glm::normalize(axis)));
  TriMesh out = mesh;
  for (auto& v : out.vertices)
    if (in_left_wing(v, shoulder, left)) v = shoulder + turn * (v - shoulder);
  return out;
}

// The left wing cut away: every triangle with a corner in it is removed (the mesh is left open there).
inline TriMesh wing_removed(const TriMesh& mesh, const glm::dvec3& shoulder, const glm::dvec3& left) {
  TriMesh out;
  std::vector<std::int32_t> index(mesh.vertices.size(), -1);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (!in_left_wing(mesh.vertices[v], shoulder, left)) {
      index[v] = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[v]);
    }
  for (const auto& t : mesh.triangles)
    if (index[t[0]] >= 0 && index[t[1]] >= 0 && index[t[2]] >= 0)
      out.triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
  return out;
}

}  // namespace ivorybill::surface::testing
