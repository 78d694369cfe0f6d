#include "phantom/true_bone_mask.h"

#include <array>

namespace ivorybill::phantom {

LabelMap true_bone_mask(const Phantom& ph, const std::vector<std::string>& without) {
  std::array<bool, 256> dropped{};
  for (const auto& b : ph.truth["bones"])
    for (const std::string& name : without)
      if (b["name"] == name) dropped[static_cast<std::uint8_t>(b["id"].get<int>())] = true;
  LabelMap m = ph.bones;
  for (auto& v : m.voxels) v = v && !dropped[v] ? 1 : 0;
  return m;
}

}  // namespace ivorybill::phantom
