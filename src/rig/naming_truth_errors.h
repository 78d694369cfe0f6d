// Bone names measured against a known truth (the phantom's bone label map, labels_bones.nrrd): each named bone's
// voxels vote for the true bone they lie in, and a name is wrong when the majority is another bone. A bone named
// as another is the error a user cannot see in a rig; a bone left unnamed with its reason is not an error.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "rig/bone_separation.h"

namespace ivorybill::rig {

struct NamingCheck {
  struct Entry {
    std::string name;       // the name given
    std::string truth;      // the true bone most of its voxels lie in ("" when none: outside every true bone)
    double fraction = 0.0;  // share of its voxels (within true bones) in that bone
  };
  std::vector<Entry> right, wrong, unverified;
  nlohmann::json to_json() const;  // {"named", "right", "wrong": [{name, truth, fraction}], "unverified": [...]}
};

// `truth_bones`: label map of true bone ids (any geometry: voxels are matched by physical position); `truth_names`:
// id -> name. Throws InvalidInputError when the truth map does not overlap the separation's labels at all.
NamingCheck check_names_against_truth(const BoneSeparationResult& separation, const LabelMap& truth_bones,
                                      const std::map<int, std::string>& truth_names);

// id -> name of the truth document's bones ({"bones": [{"id", "name"}, ...]}).
std::map<int, std::string> truth_bone_names(const nlohmann::json& truth);

}  // namespace ivorybill::rig
