// Landmarks as a user places them in 3D Slicer to seed bone separation, taken from the phantom's truth:
// per bone, the voxel of that bone (and, when asked, brighter than min_hu in the CT — inside the bone's
// cortex) nearest the bone's centroid, named as the bone. Units: mm, LPS.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "phantom/phantom.h"

namespace ivorybill::phantom {

// (bone name, point) in the truth's bone order; bones with no voxel above min_hu are left out.
std::vector<std::pair<std::string, glm::dvec3>> bone_landmarks(const Phantom& ph, double min_hu = -1e9);

}  // namespace ivorybill::phantom
