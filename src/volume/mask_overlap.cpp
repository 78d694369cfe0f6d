#include "volume/mask_overlap.h"

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

void require_same_size(const LabelMap& a, const LabelMap& b, const char* what) {
  if (a.voxels.size() != b.voxels.size())
    throw InvalidInputError(
        fmt::format("{}: the two label maps hold {} and {} voxels", what, a.voxels.size(), b.voxels.size()));
}

}  // namespace

double dice_coefficient(const LabelMap& a, const LabelMap& b) {
  require_same_size(a, b, "dice_coefficient");
  long long na = 0, nb = 0, both = 0;
  for (std::size_t n = 0; n < a.voxels.size(); ++n) {
    na += a.voxels[n] != 0;
    nb += b.voxels[n] != 0;
    both += a.voxels[n] != 0 && b.voxels[n] != 0;
  }
  return na + nb > 0 ? 2.0 * static_cast<double>(both) / static_cast<double>(na + nb) : 0.0;
}

double fraction_of_label_in(const LabelMap& mask, const LabelMap& labels, std::uint8_t label) {
  require_same_size(mask, labels, "fraction_of_label_in");
  long long all = 0, in = 0;
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (labels.voxels[n] == label) {
      ++all;
      in += mask.voxels[n] != 0;
    }
  return all ? static_cast<double>(in) / static_cast<double>(all) : 0.0;
}

}  // namespace ivorybill::volume
