#include "rig/wing_plausibility.h"

#include <map>

#include <fmt/format.h>

namespace ivorybill::rig {

std::vector<std::string> withdraw_implausible_wings(const std::vector<CentreEstimate*>& centres,
                                                    double body_length_mm) {
  std::map<std::string, CentreEstimate*> by_name;
  for (CentreEstimate* e : centres) by_name[e->joint] = e;
  const double min_mm = min_wing_bone_fraction * body_length_mm;
  std::vector<std::string> warnings;
  for (const std::string s : {"l_", "r_"}) {
    const std::vector<std::string> wing = {s + "shoulder", s + "elbow", s + "wrist"};
    for (std::size_t k = 0; k + 1 < wing.size(); ++k) {
      const auto a = by_name.find(wing[k]), z = by_name.find(wing[k + 1]);
      if (a == by_name.end() || z == by_name.end() || !a->second->identifiable || !z->second->identifiable) continue;
      const double length = glm::length(z->second->centre - a->second->centre);
      if (length >= min_mm) continue;
      const std::string why = fmt::format(
          "{} lies {:.1f} mm from {}: a {} shorter than {:.0f} % of the body length ({:.1f} mm) is no bone, so the "
          "pieces named on this wing are not what they are named (see bones.json)",
          wing[k + 1], length, wing[k], k == 0 ? "humerus" : "radius", 100.0 * min_wing_bone_fraction, min_mm);
      warnings.push_back(why + fmt::format("; the centres of {} and after it on the wing are withdrawn", wing[k]));
      for (std::size_t m = k; m < wing.size(); ++m)
        if (const auto it = by_name.find(wing[m]); it != by_name.end() && it->second->identifiable) {
          CentreEstimate& e = *it->second;
          e.identifiable = false;
          e.reason = m == k + 1 ? why : fmt::format("{}: withdrawn with the wing ({})", wing[m], why);
          e.covariance = glm::dmat3(unidentified_variance_mm2);
        }
      break;
    }
  }
  return warnings;
}

}  // namespace ivorybill::rig
