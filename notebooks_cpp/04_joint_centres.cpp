// Notebook 04 — joint centres: geometric (fits to the articular surfaces), functional (the bones' motion
// between two scanned poses: SCoRE for the shoulder, SARA for the elbow and wrist) and the two combined
// by their covariances, against the phantom's true joint centres; then the joints placed by rules.
//
// Input:  none — the sample phantom is made in code in both poses (wings tucked, wings spread).
// Output: in the folder given as second argument (default: notebook_04_out/): tucked_bones.mrk.json (the
//         landmarks used, a point inside each bone as a researcher would place them in 3D Slicer),
//         joints.json and rig.json as the rig stage writes them; a printed table of the fitted joints' errors,
//         then the errors of the joints placed by rules (neck, head, tail, digits, legs, end sites).
// Run: build/notebooks/notebook_04_joint_centres <repository root> [output folder]
//
// The library's entry point, rig::estimate_joints, runs here as the rig stage runs it, on the true bone labels
// of both poses, with landmarks seeding the first pose's bone separation, so that the numbers are those of the
// joint fits, not of the bone mask or the automatic naming (pipelines/rig.yaml runs the same from the CT). The
// second pose is not separated: each wing bone is found in its whole bone mask (rig/pose_tracking.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "io/slicer_markups.h"
#include "phantom/bone_landmarks.h"
#include "phantom/phantom.h"
#include "phantom/true_bone_mask.h"
#include "rig/bone_separation.h"
#include "rig/joint_estimation.h"
#include "rig/joint_truth_errors.h"
#include "rig/rig_model.h"

using namespace ivorybill;

int main(int argc, char** argv) {
  const std::filesystem::path out = argc > 2 ? argv[2] : "notebook_04_out";
  std::filesystem::create_directories(out);

  // 1. The specimen in two poses.
  phantom::PhantomOptions po;
  po.preset = phantom::Preset::sample;
  const phantom::Phantom tucked = phantom::make_phantom(po);
  po.pose = phantom::Pose::spread;
  const phantom::Phantom spread = phantom::make_phantom(po);

  // 2. The first pose's bones, separated and named with a landmark inside each (the voxel of the bone nearest its
  //    centroid, phantom/bone_landmarks.h), as a researcher would seed them in 3D Slicer.
  std::vector<rig::BoneSeed> seeds;
  std::vector<io::MarkupPoint> marks;
  for (const auto& [name, p] : phantom::bone_landmarks(tucked)) seeds.push_back({name, p}), marks.push_back({name, p});
  io::write_mrk_json(out / "tucked_bones.mrk.json", marks, "bones");
  const LabelMap first = phantom::true_bone_mask(tucked);
  const rig::BoneSeparationResult sep = rig::separate_bones(first, std::nullopt, seeds);

  // 3. Every joint: geometric fits, the second pose's bones tracked and the functional lines, combined; then the
  //    joints placed by rules.
  const LabelMap second = phantom::true_bone_mask(spread);
  const rig::JointEstimation est = rig::estimate_joints(sep, &second);
  write_file_atomic(out / "joints.json", est.to_json().dump(2) + "\n");
  const rig::Rig built = rig::build_rig(est.rig_centres(), {sep.axes.anterior, sep.axes.left, sep.axes.dorsal});
  write_file_atomic(out / "rig.json", rig::rig_to_json(built).dump(2) + "\n");

  // 4. The table: error against the truth per joint and estimate, and the reported sd.
  const auto& g = first.geometry.spacing;
  const double voxel = std::cbrt(g.x * g.y * g.z);
  const nlohmann::json t = rig::joint_errors_against_truth(est, rig::truth_joint_centres(tucked.truth), voxel);
  std::printf("sample phantom, tucked -> spread; 1 voxel = %.2f mm\n", voxel);
  std::printf("%-11s | %-22s | %-27s | %-22s\n", "joint", "geometric err / sd (mm)", "functional line dist / sd",
              "combined err / sd (mm)");
  auto cell = [](const nlohmann::json& e, const char* err, const char* sd) {
    if (e.is_null() || !e.contains(err)) return std::string("not identifiable");
    char b[64];
    std::snprintf(b, sizeof b, "%5.2f / %5.2f (%.1f sd)", e[err].get<double>(), e[sd].get<double>(),
                  e[err].get<double>() / std::max(e[sd].get<double>(), 1e-9));
    return std::string(b);
  };
  int combined_within_voxel = 0, compared = 0;
  double worst_voxels = 0.0;
  const nlohmann::json none;
  for (const rig::JointRecord& r : est.joints) {
    if (r.origin != rig::JointOrigin::fitted || !t["joints"].contains(r.joint)) continue;
    const nlohmann::json& e = t["joints"][r.joint];
    std::printf("%-11s | %-22s | %-27s | %-22s\n", r.joint.c_str(),
                cell(e.value("geometric", none), "error_mm", "sd_mm").c_str(),
                cell(e.value("functional", none), "line_distance_mm", "sd_across_mm").c_str(),
                cell(e.value("combined", none), "error_mm", "sd_mm").c_str());
    if (!e.contains("combined")) continue;
    const double err = e["combined"]["error_voxels"].get<double>();
    ++compared, combined_within_voxel += err < 1.0, worst_voxels = std::max(worst_voxels, err);
  }
  // The rig's other joints, placed by rules from the first scan (rig/rule_joints.h): each with its rule and an sd
  // of how far the rule may be off.
  std::printf("\nplaced by rules:\n");
  for (const rig::JointRecord& r : est.joints)
    if (r.origin == rig::JointOrigin::rule && t["joints"].contains(r.joint))
      std::printf("  %-16s %s  %s\n", r.joint.c_str(), cell(t["joints"][r.joint], "error_mm", "sd_mm").c_str(),
                  r.combined.method.c_str());
  for (const std::string& w : est.warnings) std::printf("warning: %s\n", w.c_str());
  for (const rig::JointRecord& r : est.joints)  // reasons name their joint
    if (!r.combined.identifiable) std::printf("%s\n", r.combined.reason.c_str());
  std::printf("combined within 1 voxel: %d of %d, the farthest %.2f voxels; joints.json and rig.json in %s\n",
              combined_within_voxel, compared, worst_voxels, out.string().c_str());

  // The notebook is also a test. On the true bones every wing joint has a combined centre within 1.5 voxels of the
  // truth, and at least half of them within one (measured: elbows 0.5, wrists 0.8 and 1.0, shoulders
  // 1.05 voxels).
  const bool ok = compared == 6 && worst_voxels < 1.5 && 2 * combined_within_voxel >= compared;
  std::printf("%s\n", ok ? "notebook 04: ok" : "notebook 04: fewer combined centres within a voxel than expected");
  return ok ? 0 : 1;
}
