#include "rig/naming_truth_errors.h"

#include <cmath>
#include <vector>

#include "core/error.h"

namespace ivorybill::rig {

namespace {

bool is_radioulna_of(const std::string& name, const std::string& truth) {
  for (const std::string s : {"l_", "r_"})
    if (name == s + "radioulna") return truth == s + "radius" || truth == s + "ulna";
  return false;
}

}  // namespace

nlohmann::json NamingCheck::to_json() const {
  auto list = [](const std::vector<Entry>& entries) {
    nlohmann::json j = nlohmann::json::array();
    for (const Entry& e : entries) j.push_back({{"name", e.name}, {"truth", e.truth}, {"fraction", e.fraction}});
    return j;
  };
  return {{"named", right.size() + wrong.size() + unverified.size()},
          {"right", right.size()},
          {"wrong", list(wrong)},
          {"unverified", list(unverified)}};
}

std::map<int, std::string> truth_bone_names(const nlohmann::json& truth) {
  std::map<int, std::string> names;
  if (!truth.contains("bones")) return names;
  for (const auto& b : truth.at("bones"))
    if (b.contains("id") && b.contains("name")) names[b.at("id").get<int>()] = b.at("name").get<std::string>();
  return names;
}

NamingCheck check_names_against_truth(const BoneSeparationResult& separation, const LabelMap& truth_bones,
                                      const std::map<int, std::string>& truth_names) {
  const LabelMap& labels = separation.labels;
  const ImageGeometry& g = labels.geometry;
  const ImageGeometry& t = truth_bones.geometry;
  // votes[label][truth id]
  std::vector<std::vector<std::int64_t>> votes(separation.bones.size() + 1, std::vector<std::int64_t>(256, 0));
  std::int64_t matched = 0;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const std::uint8_t l = labels.voxels[g.linear_index(i, j, k)];
        if (l == 0 || l > separation.bones.size()) continue;
        const glm::dvec3 q = t.physical_to_index(g.index_to_physical(glm::dvec3(i, j, k)));
        const std::int64_t a = std::llround(q.x), b = std::llround(q.y), c = std::llround(q.z);
        if (a < 0 || b < 0 || c < 0 || a >= t.dims[0] || b >= t.dims[1] || c >= t.dims[2]) continue;
        ++votes[l][truth_bones.voxels[t.linear_index(a, b, c)]];
        ++matched;
      }
  if (matched == 0) throw InvalidInputError("naming check: the truth bone labels do not overlap the separated bones");
  NamingCheck check;
  for (const SeparatedBone& bone : separation.bones) {
    if (bone.name.empty()) continue;
    const auto& v = votes[bone.label];
    std::int64_t total = 0, best = 0;
    int best_id = 0;
    for (int id = 1; id < 256; ++id) {
      total += v[id];
      if (v[id] > best) best = v[id], best_id = id;
    }
    NamingCheck::Entry e{bone.name, "", 0.0};
    if (best_id == 0 || !truth_names.contains(best_id)) {
      check.unverified.push_back(e);
      continue;
    }
    e.truth = truth_names.at(best_id);
    e.fraction = static_cast<double>(best) / static_cast<double>(total);
    // "neck" is the name of a neck whose vertebrae could not be separated: right when it is mostly vertebrae; a
    // radioulna, of a forearm in one piece: right when it is mostly that side's radius or ulna.
    const bool right = e.truth == bone.name || (bone.name == "neck" && e.truth.rfind("cervical_", 0) == 0) ||
                       is_radioulna_of(bone.name, e.truth);
    (right ? check.right : check.wrong).push_back(e);
  }
  return check;
}

}  // namespace ivorybill::rig
