// Joint estimates measured against a known truth (the phantom's truth.json): per joint the reported centre's
// error and its error in sds, the geometric estimate's, and the functional line's distance from the true centre
// across the line; the bone lengths against the truth's joint-to-joint distances; the root's offset.
// Units: mm, and voxels of the first scan (`voxel_mm`).
#pragma once

#include <map>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "rig/joint_estimation.h"

namespace ivorybill::rig {

// Named joint centres of a truth document ({"joints": [{"name", "centre_mm": [x, y, z]}, ...]}, mm LPS); entries
// without both fields are skipped.
std::map<std::string, glm::dvec3> truth_joint_centres(const nlohmann::json& truth);

// {"voxel_size_mm", "joints": {name: {error_mm, error_voxels, sd_mm, error_over_sd, geometric: {...},
//  functional: {point_error_mm, line_distance_mm, line_distance_voxels, sd_across_mm, line_distance_over_sd},
//  combined: {...}}}, "bone_lengths": {bone: {length_mm, truth_mm, error_percent}}, "compared", "mean_error_mm",
//  "max_error_mm", "root_offset_mm"}; null where nothing is compared.
nlohmann::json joint_errors_against_truth(const JointEstimation& estimation,
                                          const std::map<std::string, glm::dvec3>& truth, double voxel_mm);

}  // namespace ivorybill::rig
