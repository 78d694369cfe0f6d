#include "phantom/variation.h"

#include <cmath>
#include <functional>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::phantom {

std::string to_string(BoneInterior b) {
  switch (b) {
    case BoneInterior::as_built:
      return "as_built";
    case BoneInterior::hollow:
      return "hollow";
    case BoneInterior::marrow:
      return "marrow";
    case BoneInterior::solid:
      return "solid";
  }
  return "?";
}

BoneInterior parse_bone_interior(const std::string& s) {
  for (BoneInterior b : {BoneInterior::as_built, BoneInterior::hollow, BoneInterior::marrow, BoneInterior::solid})
    if (to_string(b) == s) return b;
  throw ConfigError("unknown bone interior '" + s + "' (allowed: as_built, hollow, marrow, solid)");
}

namespace {

using R = VariationRanges;

// One numeric field of a variation with its allowed range: validation, JSON and drawing all walk this list, so a
// field cannot be range-checked in one place and forgotten in another.
struct NumberField {
  std::string name;
  double lo, hi;
  std::function<double&(Variation&)> ref;
};

std::vector<NumberField> number_fields() {
  std::vector<NumberField> f = {
      {"size_scale", R::min_size, R::max_size, [](Variation& v) -> double& { return v.size_scale; }},
      {"bone_thickness_scale", R::min_scale, R::max_scale,
       [](Variation& v) -> double& { return v.bone_thickness_scale; }},
      {"cortex_scale", R::min_scale, R::max_scale, [](Variation& v) -> double& { return v.cortex_scale; }},
      {"bone_hu", R::min_bone_hu, R::max_bone_hu, [](Variation& v) -> double& { return v.bone_hu; }},
      {"slice_ratio", R::min_slice_ratio, R::max_slice_ratio, [](Variation& v) -> double& { return v.slice_ratio; }},
  };
  for (int side : {1, -1}) {
    const std::string w = side > 0 ? "left_wing." : "right_wing.";
    const std::string l = side > 0 ? "left_leg." : "right_leg.";
    auto wing = [side](Variation& v) -> WingVariation& { return side > 0 ? v.left_wing : v.right_wing; };
    auto leg = [side](Variation& v) -> LegVariation& { return side > 0 ? v.left_leg : v.right_leg; };
    f.push_back({w + "humerus_scale", R::min_scale, R::max_scale,
                 [wing](Variation& v) -> double& { return wing(v).humerus_scale; }});
    f.push_back({w + "forearm_scale", R::min_scale, R::max_scale,
                 [wing](Variation& v) -> double& { return wing(v).forearm_scale; }});
    f.push_back(
        {w + "hand_scale", R::min_scale, R::max_scale, [wing](Variation& v) -> double& { return wing(v).hand_scale; }});
    for (int a = 0; a < 3; ++a)
      f.push_back({w + "shoulder_deg." + "xyz"[a], -R::max_shoulder_deg, R::max_shoulder_deg,
                   [wing, a](Variation& v) -> double& { return wing(v).shoulder_deg[a]; }});
    f.push_back({w + "elbow_deg", -R::max_fold_deg, R::max_fold_deg,
                 [wing](Variation& v) -> double& { return wing(v).elbow_deg; }});
    f.push_back({w + "wrist_deg", -R::max_fold_deg, R::max_fold_deg,
                 [wing](Variation& v) -> double& { return wing(v).wrist_deg; }});
    f.push_back(
        {l + "femur_scale", R::min_scale, R::max_scale, [leg](Variation& v) -> double& { return leg(v).femur_scale; }});
    f.push_back({l + "tibiotarsus_scale", R::min_scale, R::max_scale,
                 [leg](Variation& v) -> double& { return leg(v).tibiotarsus_scale; }});
    f.push_back({l + "tarsometatarsus_scale", R::min_scale, R::max_scale,
                 [leg](Variation& v) -> double& { return leg(v).tarsometatarsus_scale; }});
    f.push_back(
        {l + "hip_deg", -R::max_leg_deg, R::max_leg_deg, [leg](Variation& v) -> double& { return leg(v).hip_deg; }});
    f.push_back(
        {l + "knee_deg", -R::max_leg_deg, R::max_leg_deg, [leg](Variation& v) -> double& { return leg(v).knee_deg; }});
    f.push_back({l + "ankle_deg", -R::max_leg_deg, R::max_leg_deg,
                 [leg](Variation& v) -> double& { return leg(v).ankle_deg; }});
  }
  return f;
}

// A JSON path "a.b.c" inside an object.
const nlohmann::json* find_path(const nlohmann::json& j, const std::string& path) {
  const nlohmann::json* cur = &j;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!cur->is_object() || !cur->contains(key)) return nullptr;
    cur = &cur->at(key);
    if (dot == std::string::npos) return cur;
    start = dot + 1;
  }
}

void set_path(nlohmann::json& j, const std::string& path, const nlohmann::json& value) {
  nlohmann::json* cur = &j;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    if (dot == std::string::npos) {
      (*cur)[path.substr(start)] = value;
      return;
    }
    cur = &(*cur)[path.substr(start, dot - start)];
    start = dot + 1;
  }
}

// Counter-based uniform deviates from the seed (splitmix64), the same on every platform.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

 private:
  std::uint64_t next() {
    std::uint64_t x = (state_ += 0x9E3779B97F4A7C15ull);
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }
  std::uint64_t state_;
};

std::string range_error(const std::string& field, double value, double lo, double hi, const char* unit = "") {
  return fmt::format("{} = {} is outside {} ... {}{}", field, value, lo, hi, unit);
}

}  // namespace

std::string Variation::validate() const {
  Variation copy = *this;
  for (const auto& f : number_fields()) {
    const double v = f.ref(copy);
    if (!std::isfinite(v) || v < f.lo || v > f.hi) return range_error(f.name, v, f.lo, f.hi);
  }
  if (joint_space_mm &&
      (!std::isfinite(*joint_space_mm) || *joint_space_mm < 0.0 || *joint_space_mm > R::max_joint_space_mm))
    return range_error("joint_space_mm", *joint_space_mm, 0.0, R::max_joint_space_mm, " mm");
  if (voxel_mm && (!std::isfinite(*voxel_mm) || *voxel_mm < R::min_voxel_mm || *voxel_mm > R::max_voxel_mm))
    return range_error("voxel_mm", *voxel_mm, R::min_voxel_mm, R::max_voxel_mm, " mm");
  return "";
}

nlohmann::json Variation::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  Variation copy = *this;
  for (const auto& f : number_fields()) set_path(j, f.name, f.ref(copy));
  j["seed"] = seed;
  j["interior"] = to_string(interior);
  j["joint_space_mm"] = joint_space_mm ? nlohmann::json(*joint_space_mm) : nlohmann::json(nullptr);
  j["fused_forearm"] = fused_forearm;
  j["voxel_mm"] = voxel_mm ? nlohmann::json(*voxel_mm) : nlohmann::json(nullptr);
  j["left_wing"]["pose"] = left_wing.pose ? nlohmann::json(to_string(*left_wing.pose)) : nlohmann::json(nullptr);
  j["right_wing"]["pose"] = right_wing.pose ? nlohmann::json(to_string(*right_wing.pose)) : nlohmann::json(nullptr);
  return j;
}

Variation Variation::from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw ConfigError(where + ": a variation must be a JSON object");
  Variation v;
  auto number = [&](const nlohmann::json& value, const std::string& name) {
    if (!value.is_number())
      throw ConfigError(fmt::format("{}: {} must be a number (got {})", where, name, value.dump()));
    return value.get<double>();
  };
  for (const auto& f : number_fields())
    if (const nlohmann::json* value = find_path(j, f.name)) f.ref(v) = number(*value, f.name);
  if (const auto* s = find_path(j, "seed"); s && s->is_number_unsigned()) v.seed = s->get<std::uint64_t>();
  if (const auto* s = find_path(j, "interior")) {
    if (!s->is_string()) throw ConfigError(where + ": interior must be a string");
    try {
      v.interior = parse_bone_interior(s->get<std::string>());
    } catch (const ConfigError& e) {
      throw ConfigError(where + ": " + e.what());
    }
  }
  if (const auto* s = find_path(j, "joint_space_mm"); s && !s->is_null())
    v.joint_space_mm = number(*s, "joint_space_mm");
  if (const auto* s = find_path(j, "voxel_mm"); s && !s->is_null()) v.voxel_mm = number(*s, "voxel_mm");
  if (const auto* s = find_path(j, "fused_forearm")) {
    if (!s->is_boolean()) throw ConfigError(where + ": fused_forearm must be true or false");
    v.fused_forearm = s->get<bool>();
  }
  for (const char* side : {"left_wing", "right_wing"})
    if (const auto* s = find_path(j, std::string(side) + ".pose"); s && !s->is_null()) {
      if (!s->is_string()) throw ConfigError(where + ": " + side + ".pose must be tucked or spread");
      try {
        (std::string(side) == "left_wing" ? v.left_wing : v.right_wing).pose = parse_pose(s->get<std::string>());
      } catch (const ConfigError& e) {
        throw ConfigError(where + ": " + side + ".pose: " + e.what());
      }
    }
  if (const std::string why = v.validate(); !why.empty()) throw ConfigError(where + ": " + why);
  return v;
}

Variation draw_variation(std::uint64_t seed, Pose pose, double min_voxel_mm, double max_voxel_mm) {
  if (seed == 0) throw ConfigError("variation seed must be >= 1 (0 is the bundled specimen)");
  if (!(min_voxel_mm >= R::min_voxel_mm && max_voxel_mm <= R::max_voxel_mm && min_voxel_mm <= max_voxel_mm))
    throw ConfigError(fmt::format("variation voxel range {} ... {} mm must lie within {} ... {} mm", min_voxel_mm,
                                  max_voxel_mm, R::min_voxel_mm, R::max_voxel_mm));
  Draw d(seed);
  Variation v;
  v.seed = seed;
  for (const auto& f : number_fields()) f.ref(v) = d.uniform(f.lo, f.hi);
  // Ratios of 1 ... 2 are drawn, but most scans are near-isotropic: square the draw toward 1.
  v.slice_ratio = 1.0 + std::pow((v.slice_ratio - 1.0), 2.0);
  const BoneInterior kinds[] = {BoneInterior::as_built, BoneInterior::hollow, BoneInterior::marrow,
                                BoneInterior::solid};
  v.interior = kinds[static_cast<int>(d.uniform(0.0, 4.0)) % 4];
  v.fused_forearm = d.chance(0.25);
  v.joint_space_mm = d.chance(0.25) ? 0.0 : d.uniform(0.0, R::max_joint_space_mm);
  if (d.chance(1.0 / 3.0))
    (d.chance(0.5) ? v.left_wing : v.right_wing).pose = pose == Pose::tucked ? Pose::spread : Pose::tucked;
  v.voxel_mm = d.uniform(min_voxel_mm, max_voxel_mm);
  return v;
}

}  // namespace ivorybill::phantom
