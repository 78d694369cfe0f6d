// Shared by the rig stage tests: the phantom in both poses, landmark files from its true bone labels,
// the spread pose written as a scan file, and the stage run directly on artifacts.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "io/nrrd_writer.h"
#include "io/slicer_markups.h"
#include "phantom/bone_landmarks.h"
#include "phantom/phantom.h"
#include "phantom/true_bone_mask.h"
#include "pipeline/artifact_store.h"
#include "pipeline/run_directory.h"
#include "pipeline/stages/stages.h"

namespace ivorybill::pipeline::rig_test {

struct StageRun {
  nlohmann::json metrics = nlohmann::json::object();
  std::vector<std::string> warnings;
  double seconds = 0.0;
};

// Runs the rig stage on `mask` with default options overridden by `set` (numbers or text). Pneumatic
// cavities are filled only when `ct` is given (a mask made from that CT); true bone labels need none.
inline StageRun run_rig(const LabelMap& mask, const std::filesystem::path& truth, const std::filesystem::path& dir,
                        const std::map<std::string, OptionValue>& set = {}, double bone_threshold_hu = 500.0,
                        const Volume* ct = nullptr) {
  const StageDefinition def = stages::rig_stage();
  ResolvedOptions options;
  for (const auto& spec : def.options) options.set(spec.key, spec.default_value);
  options.set("pneumatic_cavities", ct != nullptr);
  for (const auto& [k, v] : set) options.set(k, v);
  ArtifactStore artifacts;
  artifacts.put("bone_mask", mask);
  if (ct) artifacts.put("volume", *ct);
  artifacts.put("thresholds", stages::Thresholds{-470.0, bone_threshold_hu, 40.0, 1000.0});
  RunDirectory run_dir(dir, "test", "test", true);
  StageRun r;
  StageContext c{options, {}, truth, artifacts, run_dir, r.metrics, r.warnings, {}};
  const auto t0 = std::chrono::steady_clock::now();
  def.run(c);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

using phantom::true_bone_mask;

// The true bone labels as a scan (bone 1000 HU, the rest 0 HU), without the bones named in `drop`: the
// second pose read from a file, with exactly the true bones.
inline void write_true_bone_scan(const phantom::Phantom& ph, const std::filesystem::path& file,
                                 const std::vector<std::string>& drop = {}) {
  const LabelMap mask = true_bone_mask(ph, drop);
  Volume v;
  v.geometry = mask.geometry;
  v.voxels.resize(mask.voxels.size());
  for (std::size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = mask.voxels[i] ? 1000 : 0;
  io::write_nrrd(file, v);
}

// The phantom's bone landmarks (phantom/bone_landmarks.h) written as 3D Slicer markups named as the bones.
inline void write_bone_landmarks(const phantom::Phantom& ph, const std::filesystem::path& file, double min_hu = -1e9) {
  std::vector<io::MarkupPoint> marks;
  for (const auto& [name, p] : phantom::bone_landmarks(ph, min_hu)) marks.push_back({name, p});
  io::write_mrk_json(file, marks, "bones");
}

}  // namespace ivorybill::pipeline::rig_test
