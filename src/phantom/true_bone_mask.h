// The phantom's true bones as a 0/1 mask (every bone whole, its cavities filled), optionally without some of them:
// what a bone mask would be with the threshold and the scan's resolution out of the way, so that tests and
// notebooks measure the joint fits alone.
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "phantom/phantom.h"

namespace ivorybill::phantom {

// 1 where the truth labels a bone not named in `without`, 0 elsewhere; the label map's geometry.
LabelMap true_bone_mask(const Phantom& ph, const std::vector<std::string>& without = {});

}  // namespace ivorybill::phantom
