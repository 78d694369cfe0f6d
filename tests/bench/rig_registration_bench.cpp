// Rigid registration of the wing bones and the sternum between the sample phantom's tucked and spread
// poses, with the options the rig stage sets (src/pipeline/stages/rig.cpp), on one thread.
//
// Per bone: median solve time of --repeats runs (default 5), the final RMS, and the error against the
// truth's relative motion of the bone. The truth motion is the Kabsch fit of the bone's primitive
// defining points (sphere/cone centres, box centres and axes, triangle corners) between the two truth
// documents: the phantom moves every bone as one rigid set of primitives (docs/phantom.md), so the fit is
// exact (its residual is printed). Errors: rotation angle of R_truth^T R, and the distance between the
// truth's and the registration's image of the bone's source centroid and of its two ends (the truth's
// joint centres of the bone, the largest of the two).
//
// Source points and target mesh are made as the rig stage makes them, but from the phantom's true bone
// labels (no bone separation): the voxel face midpoints of the bone in the tucked labels
// (rig::bone_surface_points), and the isosurface at 50 of the bone's 0/100 mask in the spread labels.
//
// Variants: "ceres" is the method before the linearised rounds (linearised_rounds false, coarse_points 0,
// prune_start_ratio 0: a Ceres solve in every ICP round over all points, every start run start_rounds
// rounds; the one difference is that a start whose round moves it less than the pose tolerances stops
// early); "linear" the defaults (rigid_registration.h).
//
//   build/bench/rig_registration_bench [--repeats N] [--variant ceres|linear|both]
//       [--displacement VOXELS] (convergence_displacement_mm in voxels instead of the stage's 0.05)
//       [--coarse N] [--prune RATIO] [--start-rounds N] (the linear variant's coarse_points,
//       prune_start_ratio, start_rounds)
// Columns: the truth's fit residual (mm) and rotation angle (deg); ms (median), rounds of the chosen start, RMS
// point-to-plane (mm), rotation error (deg), centroid and bone-end errors (mm), start chosen, rounds over all starts,
// starts pruned, and the registration's own rotation / translation sd.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <Eigen/Dense>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "phantom/phantom.h"
#include "rig/articular_patches.h"
#include "rig/pose_tracking.h"
#include "rig/rigid_registration.h"
#include "surface/isosurface.h"
#include "surface/surface_distance.h"

using namespace ivorybill;
using glm::dvec3;

namespace {

// The bone's primitive defining points in a truth document, in a fixed order.
std::vector<dvec3> primitive_points(const nlohmann::json& truth, const std::vector<int>& ids) {
  std::vector<dvec3> out;
  auto vec = [](const nlohmann::json& j) { return dvec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); };
  for (const auto& part : truth["parts"]) {
    if (part.value("role", "") != "bone") continue;
    if (std::find(ids.begin(), ids.end(), part.value("bone_id", 0)) == ids.end()) continue;
    for (const auto& prim : part["primitives"]) {
      const dvec3 centre = prim.contains("centre") ? vec(prim["centre"]) : dvec3(0.0);
      for (const auto& [key, value] : prim.items()) {
        if (!value.is_array() || value.size() != 3 || !value[0].is_number()) continue;
        if (key.rfind("axis", 0) == 0)
          out.push_back(centre + 10.0 * vec(value));
        else
          out.push_back(vec(value));
      }
    }
  }
  return out;
}

// Least-squares rigid transform a -> b (Kabsch); residual RMS in `rms`.
rig::RigidTransform kabsch(const std::vector<dvec3>& a, const std::vector<dvec3>& b, double& rms) {
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i)
    ma += Eigen::Vector3d(a[i].x, a[i].y, a[i].z), mb += Eigen::Vector3d(b[i].x, b[i].y, b[i].z);
  ma /= static_cast<double>(a.size()), mb /= static_cast<double>(b.size());
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i)
    h += (Eigen::Vector3d(a[i].x, a[i].y, a[i].z) - ma) * (Eigen::Vector3d(b[i].x, b[i].y, b[i].z) - mb).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  const Eigen::Vector3d t = mb - r * ma;
  rig::RigidTransform out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.rotation[j][i] = r(i, j);
  out.translation = dvec3(t(0), t(1), t(2));
  double s2 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s2 += glm::dot(out.apply(a[i]) - b[i], out.apply(a[i]) - b[i]);
  rms = std::sqrt(s2 / static_cast<double>(a.size()));
  return out;
}

// The bones' surface in `labels` as the rig stage's bones_mesh makes it: their 0/100 mask over their box
// grown by 2 voxels, cut at 50.
TriMesh bones_mesh(const LabelMap& labels, const std::vector<int>& ids) {
  const ImageGeometry& g = labels.geometry;
  std::array<std::int64_t, 3> lo = g.dims, hi{-1, -1, -1};
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        if (std::find(ids.begin(), ids.end(), labels.voxels[g.linear_index(i, j, k)]) != ids.end()) {
          const std::array<std::int64_t, 3> ijk{i, j, k};
          for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], ijk[a]), hi[a] = std::max(hi[a], ijk[a]);
        }
  for (int a = 0; a < 3; ++a) lo[a] = std::max<std::int64_t>(0, lo[a] - 2), hi[a] = std::min(g.dims[a] - 1, hi[a] + 2);
  Volume v;
  v.geometry = g;
  for (int a = 0; a < 3; ++a) v.geometry.dims[a] = hi[a] - lo[a] + 1;
  v.geometry.origin = g.index_to_physical(dvec3(lo[0], lo[1], lo[2]));
  v.voxels.assign(static_cast<std::size_t>(v.geometry.voxel_count()), 0);
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        if (std::find(ids.begin(), ids.end(), labels.voxels[g.linear_index(i, j, k)]) != ids.end())
          v.voxels[v.geometry.linear_index(i - lo[0], j - lo[1], k - lo[2])] = 100;
  surface::IsosurfaceOptions io;
  io.isovalue_hu = 50.0;
  return surface::extract_isosurface(v, io);
}

std::vector<std::string> split_plus(const std::string& name) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t p; (p = name.find('+', start)) != std::string::npos; start = p + 1)
    out.push_back(name.substr(start, p - start));
  out.push_back(name.substr(start));
  return out;
}

struct Row {
  double ms = 0.0, rms = 0.0, rot_err = 0.0, centroid_err = 0.0, end_err = 0.0;
  int rounds = 0, start = 0, points = 0, total = 0, pruned = 0;
  double rot_sd = 0.0, t_sd = 0.0;
  std::string error;
};

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  std::string variant = "both";
  // Overrides of the rig stage's values (negative: keep): convergence_displacement_mm in voxels, and the
  // linear variant's coarse_points, prune_start_ratio and start_rounds.
  double displacement = -1.0, prune = -1.0;
  int coarse = -1, start_rounds = -1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc)
      repeats = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--variant") && i + 1 < argc)
      variant = argv[++i];
    else if (!std::strcmp(argv[i], "--displacement") && i + 1 < argc)
      displacement = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--coarse") && i + 1 < argc)
      coarse = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--prune") && i + 1 < argc)
      prune = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--start-rounds") && i + 1 < argc)
      start_rounds = std::atoi(argv[++i]);
  }
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);

  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  const phantom::Phantom tucked = phantom::make_phantom(po);
  po.pose = phantom::Pose::spread;
  const phantom::Phantom spread = phantom::make_phantom(po);
  const phantom::SpecimenTruth t1 = phantom::SpecimenTruth::from_json(tucked.truth);
  const double voxel = surface::distance_voxel_size_mm(tucked.bones.geometry);

  // The rig stage's options (src/pipeline/stages/rig.cpp, second pose).
  rig::RigidRegistrationOptions ro = rig::bone_registration_options(voxel, 1.0);
  if (displacement >= 0.0) ro.convergence_displacement_mm = displacement * voxel;

  std::vector<std::pair<std::string, rig::RigidRegistrationOptions>> variants;
  {
    rig::RigidRegistrationOptions c = ro;
    c.linearised_rounds = false;
    c.coarse_points = 0;
    c.prune_start_ratio = 0.0;
    if (variant == "both" || variant == "ceres") variants.emplace_back("ceres", c);
    rig::RigidRegistrationOptions l = ro;
    if (coarse >= 0) l.coarse_points = coarse;
    if (prune >= 0.0) l.prune_start_ratio = prune;
    if (start_rounds > 0) l.start_rounds = start_rounds;
    if (variant == "both" || variant == "linear") variants.emplace_back("linear", l);
  }

  const std::vector<std::string> bones = {"sternum",   "l_humerus",       "l_radius+l_ulna",  "l_carpometacarpus",
                                          "r_humerus", "r_radius+r_ulna", "r_carpometacarpus"};
  std::printf("sample phantom, tucked -> spread, true bone labels, one thread, median of %d; voxel %.3f mm\n", repeats,
              voxel);
  std::printf("%-18s %6s %6s %6s | %-7s %8s %6s %7s %9s %9s %8s %6s %6s %6s %7s %6s\n", "bone", "points", "kabsch",
              "turn", "variant", "ms", "rounds", "rms mm", "rot deg", "centr mm", "ends mm", "start", "total", "pruned",
              "rot sd", "t sd");
  std::vector<std::array<double, 2>> input_ms;
  for (const std::string& bone : bones) {
    std::vector<int> ids;
    std::vector<dvec3> ends;
    for (const std::string& part : split_plus(bone)) {
      const phantom::BoneTruth& b = t1.bone(part);
      ids.push_back(b.id);
      for (int j : {b.proximal_joint, b.distal_joint})
        if (j >= 0) ends.push_back(t1.joints()[static_cast<std::size_t>(j)].centre);
    }
    double kabsch_rms = 0.0;
    const rig::RigidTransform truth =
        kabsch(primitive_points(tucked.truth, ids), primitive_points(spread.truth, ids), kabsch_rms);
    // The inputs' cost as the rig stage pays it (its registration_ms counts them with the solve).
    auto t0 = std::chrono::steady_clock::now();
    const double truth_deg = rig::rotation_angle_deg(truth.rotation);
    std::vector<dvec3> source;
    for (int id : ids) {
      const auto p = rig::bone_surface_points(tucked.bones, static_cast<std::uint8_t>(id));
      source.insert(source.end(), p.begin(), p.end());
    }
    dvec3 centroid(0.0);
    for (const auto& p : source) centroid += p;
    centroid /= static_cast<double>(source.size());
    auto t1 = std::chrono::steady_clock::now();
    const TriMesh target = bones_mesh(spread.bones, ids);
    auto t2 = std::chrono::steady_clock::now();
    input_ms.push_back({std::chrono::duration<double, std::milli>(t1 - t0).count(),
                        std::chrono::duration<double, std::milli>(t2 - t1).count()});
    for (const auto& [name, options] : variants) {
      rig::RigidRegistrationOptions o = options;
      o.bone = bone;
      Row row;
      std::vector<double> ms;
      for (int rep = 0; rep < repeats; ++rep) {
        rig::RigidRegistrationResult r;
        try {
          if (bone == "sternum") {
            try {
              r = rig::register_rigid(source, target, o, rig::RigidTransform{});
            } catch (const SolverError&) {
              r = rig::register_rigid(source, target, o);
            }
          } else {
            r = rig::register_rigid(source, target, o);
          }
        } catch (const std::exception& e) {
          row.error = e.what();
          break;
        }
        ms.push_back(r.solve_ms);
        row.rms = r.rms_mm, row.rounds = r.iterations, row.start = r.start, row.points = r.points_used;
        row.total = r.rounds_total, row.pruned = r.starts_pruned;
        row.rot_sd = r.rotation_sd_deg, row.t_sd = r.translation_sd_mm;
        row.rot_err = rig::rotation_angle_deg(glm::transpose(truth.rotation) * r.transform.rotation);
        row.centroid_err = glm::length(r.transform.apply(centroid) - truth.apply(centroid));
        row.end_err = 0.0;
        for (const auto& e : ends)
          row.end_err = std::max(row.end_err, glm::length(r.transform.apply(e) - truth.apply(e)));
      }
      if (!row.error.empty()) {
        std::printf("%-18s %6zu %6.0e %6.1f | %-7s failed: %s\n", bone.c_str(), source.size(), kabsch_rms, truth_deg,
                    name.c_str(), row.error.c_str());
        continue;
      }
      std::sort(ms.begin(), ms.end());
      row.ms = ms[ms.size() / 2];
      std::printf("%-18s %6zu %6.0e %6.1f | %-7s %8.1f %6d %7.3f %9.3f %9.3f %8.3f %6d %6d %6d %7.3f %6.3f\n",
                  bone.c_str(), source.size(), kabsch_rms, truth_deg, name.c_str(), row.ms, row.rounds, row.rms,
                  row.rot_err, row.centroid_err, row.end_err, row.start, row.total, row.pruned, row.rot_sd, row.t_sd);
      std::fflush(stdout);
    }
  }
  std::printf("inputs (ms): bone_surface_points / target isosurface per bone:");
  for (std::size_t i = 0; i < bones.size(); ++i)
    std::printf(" %s %.0f/%.0f", bones[i].c_str(), input_ms[i][0], input_ms[i][1]);
  std::printf("\n");
  return 0;
}
