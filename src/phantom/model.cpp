#include "phantom/model.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"

namespace ivorybill::phantom {

std::string to_string(Tissue t) {
  switch (t) {
    case Tissue::air:
      return "air";
    case Tissue::soft_tissue:
      return "soft_tissue";
    case Tissue::bone:
      return "bone";
    case Tissue::feather:
      return "feather";
    case Tissue::metal:
      return "metal";
    case Tissue::patagium:
      return "patagium";
  }
  return "?";
}

std::string to_string(PartRole r) {
  switch (r) {
    case PartRole::soft_tissue:
      return "soft_tissue";
    case PartRole::bone:
      return "bone";
    case PartRole::patagium:
      return "patagium";
    case PartRole::feather:
      return "feather";
    case PartRole::metal:
      return "metal";
  }
  return "?";
}

PartRole parse_part_role(const std::string& s) {
  if (s == "soft_tissue") return PartRole::soft_tissue;
  if (s == "bone") return PartRole::bone;
  if (s == "patagium") return PartRole::patagium;
  if (s == "feather") return PartRole::feather;
  if (s == "metal") return PartRole::metal;
  throw InvalidInputError("unknown part role '" + s + "' (allowed: soft_tissue, bone, patagium, feather, metal)");
}

void Part::finalize() {
  box = Aabb{};
  for (const auto& p : primitives) box.extend(bounds(p));
}

double Part::distance(const glm::dvec3& p) const {
  double d = 1e300;
  for (const auto& prim : primitives) d = std::min(d, signed_distance(prim, p));
  return d;
}

PartSet::PartSet(std::vector<Part> parts) : parts_(std::move(parts)) {
  for (auto& p : parts_) {
    p.finalize();
    bounds_.extend(p.box);
  }
  all_.resize(parts_.size());
  std::iota(all_.begin(), all_.end(), 0);
}

void PartSet::overlapping(const Aabb& box, std::vector<int>& out) const {
  for (int i = 0; i < static_cast<int>(parts_.size()); ++i)
    if (parts_[i].box.overlaps(box)) out.push_back(i);
}

void PartSet::cull(std::span<const int> in, const glm::dvec3& centre, double radius, std::vector<int>& out) const {
  for (int i : in)
    if (parts_[i].distance(centre) < radius) out.push_back(i);
}

bool PartSet::uniform(std::span<const int> candidates, const glm::dvec3& centre, double radius) const {
  for (int i : candidates) {
    const Part& part = parts_[i];
    const double d = part.distance(centre);
    if (std::abs(d) <= radius) return false;
    if (part.role == PartRole::bone && part.shell_mm > 0.0 && std::abs(d + part.shell_mm) <= radius) return false;
  }
  return true;
}

bool PartSet::prune(std::span<const int> in, const glm::dvec3& c, double r, std::vector<int>& out) const {
  // Distances at the centre; parts entirely outside the ball are dropped at once.
  thread_local std::vector<std::pair<int, double>> near;
  near.clear();
  int full_metal = -1, full_bone = -1, full_soft = -1, full_patagium = -1, full_feather = -1;
  for (int i : in) {
    const Part& p = parts_[i];
    const double d = p.distance(c);
    if (d >= r) continue;
    near.emplace_back(i, d);
    if (d > -r) continue;  // does not fill the ball
    switch (p.role) {
      case PartRole::metal:
        full_metal = i;
        break;
      case PartRole::soft_tissue:
        full_soft = i;
        break;
      case PartRole::patagium:
        full_patagium = i;
        break;
      case PartRole::feather:
        full_feather = i;
        break;
      case PartRole::bone:
        if (p.shell_mm <= 0.0 || d + p.shell_mm >= r)
          full_bone = i;  // all material
        else if (d + p.shell_mm <= -r && !p.pneumatic)
          full_soft = i;  // all marrow
        break;
    }
  }
  if (full_metal >= 0) {  // metal wins everywhere in the ball
    out.push_back(full_metal);
    return true;
  }
  bool uniform = true;
  for (const auto& [i, d] : near) {
    const Part& p = parts_[i];
    bool keep = true;
    switch (p.role) {
      case PartRole::metal:
      case PartRole::bone:
        break;  // always relevant (metal overrides, bones compete for the id, cavities override soft)
      case PartRole::soft_tissue:
        keep = full_bone < 0 && (full_soft < 0 || full_soft == i);
        break;
      case PartRole::patagium:
        keep = full_bone < 0 && full_soft < 0 && (full_patagium < 0 || full_patagium == i);
        break;
      case PartRole::feather:
        keep = full_bone < 0 && full_soft < 0 && full_patagium < 0 && (full_feather < 0 || full_feather == i);
        break;
    }
    if (!keep) continue;
    out.push_back(i);
    if (std::abs(d) <= r) uniform = false;
    if (p.role == PartRole::bone && p.shell_mm > 0.0 && std::abs(d + p.shell_mm) <= r) uniform = false;
  }
  return uniform;
}

PointInfo PartSet::evaluate(std::span<const int> candidates, const glm::dvec3& p, double near_radius) const {
  bool metal = false, cavity_air = false, soft = false, patagium = false, feather = false;
  bool bone_material = false;
  double best_outer = 0.0;  // most negative outer distance among the bone parts containing p
  int best_id = 0;
  bool near = false;
  PointInfo info;
  for (int i : candidates) {
    const Part& part = parts_[i];
    const double d = part.distance(p);
    if (std::abs(d) < near_radius) near = true;
    if (part.role == PartRole::bone && part.shell_mm > 0.0 && std::abs(d + part.shell_mm) < near_radius) near = true;
    if (d >= 0.0) continue;
    if (part.role != PartRole::feather) info.inside_skin = true;
    switch (part.role) {
      case PartRole::metal:
        metal = true;
        break;
      case PartRole::soft_tissue:
        soft = true;
        break;
      case PartRole::patagium:
        patagium = true;
        break;
      case PartRole::feather:
        feather = true;
        break;
      case PartRole::bone: {
        info.inside_bone = true;
        if (best_id == 0 || d < best_outer || (d == best_outer && part.bone_id < best_id)) {
          best_outer = d;
          best_id = part.bone_id;
        }
        if (part.shell_mm > 0.0 && d < -part.shell_mm) {  // in the cavity
          if (part.pneumatic)
            cavity_air = true;
          else
            soft = true;
        } else {
          bone_material = true;
        }
        break;
      }
    }
  }
  info.near_surface = near;
  info.bone_id = static_cast<std::uint8_t>(best_id);
  if (metal)
    info.tissue = Tissue::metal;
  else if (bone_material)
    info.tissue = Tissue::bone;
  else if (cavity_air)
    info.tissue = Tissue::air;
  else if (soft)
    info.tissue = Tissue::soft_tissue;
  else if (patagium)
    info.tissue = Tissue::patagium;
  else if (feather)
    info.tissue = Tissue::feather;
  return info;
}

PointInfo PartSet::evaluate(const glm::dvec3& p) const { return evaluate(all_, p, 0.0); }

double PartSet::skin_distance(const glm::dvec3& p) const {
  double d = 1e300;
  for (const auto& part : parts_)
    if (part.role != PartRole::feather) d = std::min(d, part.distance(p));
  return d;
}

double PartSet::bone_distance(const glm::dvec3& p) const {
  double d = 1e300;
  for (const auto& part : parts_)
    if (part.role == PartRole::bone) d = std::min(d, Part::material_distance(part.distance(p), part.shell_mm));
  return d;
}

double PartSet::bone_envelope_distance(const glm::dvec3& p) const {
  double d = 1e300;
  for (const auto& part : parts_)
    if (part.role == PartRole::bone) d = std::min(d, part.distance(p));
  return d;
}

}  // namespace ivorybill::phantom
