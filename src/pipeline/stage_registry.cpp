#include "pipeline/stage.h"
#include "pipeline/stages/stages.h"

namespace ivorybill::pipeline {

const OptionSpec* StageDefinition::find_option(const std::string& key) const {
  for (const auto& o : options)
    if (o.key == key) return &o;
  return nullptr;
}

std::vector<std::string> StageDefinition::option_keys() const {
  std::vector<std::string> keys;
  for (const auto& o : options) keys.push_back(o.key);
  return keys;
}

const std::vector<StageDefinition>& stage_registry() {
  static const std::vector<StageDefinition> registry = {
      stages::load_stage(),
      stages::hu_statistics_stage(),
      stages::thresholds_stage(),
      stages::metal_stage(),
      stages::skin_mask_stage(),
      stages::feather_removal_stage(),
      stages::bone_mask_stage(),
      stages::skin_surface_stage(),
      stages::skeleton_surface_stage(),
      stages::symmetry_stage(),
      stages::rig_stage(),
      stages::wingbeat_stage(),
      stages::skinning_stage(),
      stages::patagium_stage(),
      stages::patagium_fem_stage(),
      stages::animation_mesh_stage(),
      stages::surface_metrics_stage(),
      stages::qa_images_stage(),
  };
  return registry;
}

const StageDefinition* find_stage(const std::string& name) {
  for (const auto& s : stage_registry())
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> stage_names() {
  std::vector<std::string> names;
  for (const auto& s : stage_registry()) names.push_back(s.name);
  return names;
}

}  // namespace ivorybill::pipeline
