// SpecimenTruth: reads the geometric part of a truth document (scan, joints, bones, parts).
#include <cmath>
#include <map>

#include "core/error.h"
#include "phantom/phantom.h"

namespace ivorybill::phantom {
namespace {

const nlohmann::json& field(const nlohmann::json& j, const std::string& key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw InvalidInputError("truth: missing field " + where + key);
  return j.at(key);
}

glm::dvec3 vec3(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw InvalidInputError("truth: " + where + ": expected [x, y, z]");
  glm::dvec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) throw InvalidInputError("truth: " + where + ": expected numbers");
    v[i] = j[i].get<double>();
  }
  return v;
}

double number(const nlohmann::json& j, const std::string& where) {
  if (!j.is_number()) throw InvalidInputError("truth: " + where + ": expected a number");
  return j.get<double>();
}

std::string text(const nlohmann::json& j, const std::string& where) {
  if (!j.is_string()) throw InvalidInputError("truth: " + where + ": expected a string");
  return j.get<std::string>();
}

}  // namespace

SpecimenTruth SpecimenTruth::from_json(const nlohmann::json& truth) {
  if (!truth.is_object()) throw InvalidInputError("truth: expected a JSON object");
  const std::string format = text(field(truth, "format", ""), "format");
  if (format != "ivorybill.phantom.truth")
    throw InvalidInputError("truth: format is '" + format + "', expected 'ivorybill.phantom.truth'");
  if (number(field(truth, "version", ""), "version") != 1.0) throw InvalidInputError("truth: version must be 1");

  SpecimenTruth t;
  const auto& scan = field(truth, "scan", "");
  const auto& dims = field(scan, "dims", "scan.");
  if (!dims.is_array() || dims.size() != 3) throw InvalidInputError("truth: scan.dims: expected 3 integers");
  for (int i = 0; i < 3; ++i) {
    if (!dims[i].is_number_integer() || dims[i].get<long long>() <= 0)
      throw InvalidInputError("truth: scan.dims: expected 3 positive integers");
    t.geometry_.dims[i] = dims[i].get<long long>();
  }
  t.geometry_.spacing = vec3(field(scan, "spacing_mm", "scan."), "scan.spacing_mm");
  t.geometry_.origin = vec3(field(scan, "origin_mm", "scan."), "scan.origin_mm");
  const auto& dir = field(scan, "direction", "scan.");
  if (!dir.is_array() || dir.size() != 3) throw InvalidInputError("truth: scan.direction: expected 3 columns");
  for (int c = 0; c < 3; ++c) t.geometry_.direction[c] = vec3(dir[c], "scan.direction[" + std::to_string(c) + "]");

  const auto& joints = field(truth, "joints", "");
  if (!joints.is_array()) throw InvalidInputError("truth: joints: expected an array");
  std::map<std::string, int> joint_index;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string w = "joints[" + std::to_string(i) + "].";
    JointTruth j;
    j.name = text(field(joints[i], "name", w), w + "name");
    const auto& parent = field(joints[i], "parent", w);
    if (parent.is_null())
      j.parent = -1;
    else {
      const std::string p = text(parent, w + "parent");
      if (!joint_index.count(p)) throw InvalidInputError("truth: " + w + "parent: unknown joint '" + p + "'");
      j.parent = joint_index[p];
    }
    j.centre = vec3(field(joints[i], "centre_mm", w), w + "centre_mm");
    j.articulation = field(joints[i], "articulation", w).get<bool>();
    joint_index[j.name] = static_cast<int>(t.joints_.size());
    t.joints_.push_back(j);
  }
  const auto joint_of = [&](const nlohmann::json& v, const std::string& w) {
    if (v.is_null()) return -1;
    const std::string n = text(v, w);
    if (!joint_index.count(n)) throw InvalidInputError("truth: " + w + ": unknown joint '" + n + "'");
    return joint_index[n];
  };

  const auto& bones = field(truth, "bones", "");
  if (!bones.is_array()) throw InvalidInputError("truth: bones: expected an array");
  for (std::size_t i = 0; i < bones.size(); ++i) {
    const std::string w = "bones[" + std::to_string(i) + "].";
    BoneTruth b;
    b.id = static_cast<int>(number(field(bones[i], "id", w), w + "id"));
    if (b.id < 1 || b.id > 255) throw InvalidInputError("truth: " + w + "id: must be 1...255");
    b.name = text(field(bones[i], "name", w), w + "name");
    b.proximal_joint = joint_of(field(bones[i], "proximal_joint", w), w + "proximal_joint");
    b.distal_joint = joint_of(field(bones[i], "distal_joint", w), w + "distal_joint");
    const auto& len = field(bones[i], "length_mm", w);
    b.length_mm = len.is_null() ? 0.0 : number(len, w + "length_mm");
    b.cortical_mm = number(field(bones[i], "cortical_thickness_mm", w), w + "cortical_thickness_mm");
    b.pneumatic = text(field(bones[i], "cavity", w), w + "cavity") == "air";
    b.long_bone = field(bones[i], "long_bone", w).get<bool>();
    t.bones_.push_back(b);
  }

  const auto& parts = field(truth, "parts", "");
  if (!parts.is_array()) throw InvalidInputError("truth: parts: expected an array");
  std::vector<Part> list;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string w = "parts[" + std::to_string(i) + "].";
    Part p;
    p.name = text(field(parts[i], "name", w), w + "name");
    try {
      p.role = parse_part_role(text(field(parts[i], "role", w), w + "role"));
    } catch (const InvalidInputError& e) {
      throw InvalidInputError("truth: " + w + "role: " + e.what());
    }
    if (p.role == PartRole::bone) {
      p.bone_id = static_cast<int>(number(field(parts[i], "bone_id", w), w + "bone_id"));
      p.shell_mm = number(field(parts[i], "shell_thickness_mm", w), w + "shell_thickness_mm");
      p.pneumatic = text(field(parts[i], "cavity", w), w + "cavity") == "air";
    }
    const auto& prims = field(parts[i], "primitives", w);
    if (!prims.is_array() || prims.empty())
      throw InvalidInputError("truth: " + w + "primitives: expected a non-empty array");
    for (std::size_t k = 0; k < prims.size(); ++k)
      p.primitives.push_back(primitive_from_json(prims[k], "truth: " + w + "primitives[" + std::to_string(k) + "]"));
    list.push_back(std::move(p));
  }
  t.parts_ = PartSet(std::move(list));
  return t;
}

glm::dvec3 SpecimenTruth::joint_centre(const std::string& name) const {
  for (const auto& j : joints_)
    if (j.name == name) return j.centre;
  throw InvalidInputError("truth: no joint named '" + name + "'");
}

const BoneTruth& SpecimenTruth::bone(const std::string& name) const {
  for (const auto& b : bones_)
    if (b.name == name) return b;
  throw InvalidInputError("truth: no bone named '" + name + "'");
}

const BoneTruth& SpecimenTruth::bone(int id) const {
  for (const auto& b : bones_)
    if (b.id == id) return b;
  throw InvalidInputError("truth: no bone with id " + std::to_string(id));
}

int SpecimenTruth::max_bone_id() const {
  int m = 0;
  for (const auto& b : bones_) m = std::max(m, b.id);
  return m;
}

}  // namespace ivorybill::phantom
