#include "volume/mask_edits.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "volume/crop.h"

namespace ivorybill::volume {
namespace {

int line_of(const YAML::Node& n) { return n.Mark().is_null() ? 0 : n.Mark().line + 1; }

[[noreturn]] void fail(const std::string& source, const YAML::Node& at, const std::string& what) {
  throw ConfigError(fmt::format("{}:{}: {}", source, line_of(at), what));
}

double number(const std::string& source, const YAML::Node& n, const std::string& field) {
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) fail(source, n, fmt::format("{}: {} is not a finite number", field, n.Scalar()));
    return v;
  } catch (const YAML::Exception&) {
    fail(source, n, fmt::format("{}: expected a number, got '{}'", field, n.IsScalar() ? n.Scalar() : "a list or map"));
  }
}

std::vector<double> numbers(const std::string& source, const YAML::Node& n, const std::string& field, std::size_t count) {
  if (!n.IsSequence() || n.size() != count)
    fail(source, n, fmt::format("{}: expected a list of {} numbers", field, count));
  std::vector<double> v;
  for (std::size_t i = 0; i < count; ++i) v.push_back(number(source, n[i], fmt::format("{}[{}]", field, i)));
  return v;
}

void check_keys(const std::string& source, const YAML::Node& map, const std::vector<std::string>& allowed,
                const std::string& where) {
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(source, it->first, fmt::format("{}: unknown key '{}' (allowed: {})", where, key, list));
    }
  }
}

std::string action_name(MaskEditAction a) {
  return a == MaskEditAction::erase ? "erase" : a == MaskEditAction::add ? "add" : "keep";
}

bool inside_polygon(const std::vector<glm::dvec2>& poly, glm::dvec2 p) {
  bool in = false;
  for (std::size_t a = 0, b = poly.size() - 1; a < poly.size(); b = a++) {
    const glm::dvec2 u = poly[a], v = poly[b];
    if ((u.y > p.y) != (v.y > p.y) && p.x < (v.x - u.x) * (p.y - u.y) / (v.y - u.y) + u.x) in = !in;
  }
  return in;
}

}  // namespace

MaskEdits parse_mask_edits(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(fmt::format("{}:{}: not valid YAML: {}", source, e.mark.line + 1, e.msg));
  }
  if (!root.IsMap()) throw ConfigError(fmt::format("{}: expected a map with an 'edits' list (docs/mask_edits.md)", source));
  check_keys(source, root, {"format", "version", "edits"}, "top level");
  if (root["format"] && root["format"].as<std::string>() != "ivorybill.mask_edits")
    fail(source, root["format"], fmt::format("format: '{}'; expected 'ivorybill.mask_edits'", root["format"].as<std::string>()));
  if (root["version"] && number(source, root["version"], "version") != 1)
    fail(source, root["version"], fmt::format("version: {}; this reader knows version 1", root["version"].Scalar()));
  const YAML::Node list = root["edits"];
  if (!list || !list.IsSequence()) throw ConfigError(fmt::format("{}: 'edits' must be a list (docs/mask_edits.md)", source));
  MaskEdits out;
  out.source = source;
  for (std::size_t e = 0; e < list.size(); ++e) {
    const YAML::Node n = list[e];
    const std::string where = fmt::format("edits[{}]", e);
    if (!n.IsMap()) fail(source, n, where + ": expected a map with action and box or polygon");
    check_keys(source, n, {"action", "frame", "box", "polygon", "slices", "label"}, where);
    MaskEdit m;
    m.line = line_of(n);
    if (n["label"]) m.label = n["label"].as<std::string>();
    if (!n["action"]) fail(source, n, where + ": missing 'action' (erase, add or keep)");
    const std::string action = n["action"].as<std::string>();
    if (action == "erase") m.action = MaskEditAction::erase;
    else if (action == "add") m.action = MaskEditAction::add;
    else if (action == "keep") m.action = MaskEditAction::keep;
    else fail(source, n["action"], fmt::format("{}.action: '{}'; allowed: erase, add, keep", where, action));
    const std::string frame = n["frame"] ? n["frame"].as<std::string>() : "lps_mm";
    if (frame == "lps_mm") m.frame = MaskEditFrame::lps_mm;
    else if (frame == "voxel") m.frame = MaskEditFrame::voxel;
    else fail(source, n["frame"], fmt::format("{}.frame: '{}'; allowed: lps_mm, voxel", where, frame));
    if (static_cast<bool>(n["box"]) == static_cast<bool>(n["polygon"]))
      fail(source, n, where + ": give exactly one of 'box' or 'polygon'");
    if (n["box"]) {
      const YAML::Node b = n["box"];
      if (!b.IsMap()) fail(source, b, where + ".box: expected {min: [x, y, z], max: [x, y, z]}");
      check_keys(source, b, {"min", "max"}, where + ".box");
      if (!b["min"] || !b["max"]) fail(source, b, where + ".box: needs both 'min' and 'max'");
      const auto lo = numbers(source, b["min"], where + ".box.min", 3), hi = numbers(source, b["max"], where + ".box.max", 3);
      m.box_min = {lo[0], lo[1], lo[2]};
      m.box_max = {hi[0], hi[1], hi[2]};
      for (int a = 0; a < 3; ++a)
        if (m.box_max[a] < m.box_min[a])
          fail(source, b, fmt::format("{}.box: max[{}] = {} is below min[{}] = {}", where, a, m.box_max[a], a, m.box_min[a]));
      if (n["slices"]) fail(source, n["slices"], where + ".slices: only for a polygon (a box has its own z range)");
    } else {
      m.is_box = false;
      const YAML::Node p = n["polygon"];
      if (!p.IsSequence() || p.size() < 3) fail(source, p, where + ".polygon: expected a list of at least 3 [x, y] points");
      for (std::size_t q = 0; q < p.size(); ++q) {
        const auto xy = numbers(source, p[q], fmt::format("{}.polygon[{}]", where, q), 2);
        m.polygon.emplace_back(xy[0], xy[1]);
      }
      if (!n["slices"])
        fail(source, n, where + ": a polygon needs 'slices': [first, last] (k indices, or z in mm for lps_mm)");
      const auto s = numbers(source, n["slices"], where + ".slices", 2);
      m.slice_lo = s[0];
      m.slice_hi = s[1];
      if (m.slice_hi < m.slice_lo)
        fail(source, n["slices"], fmt::format("{}.slices: last ({}) is below first ({})", where, m.slice_hi, m.slice_lo));
    }
    out.edits.push_back(std::move(m));
  }
  return out;
}

MaskEdits read_mask_edits(const std::filesystem::path& path) {
  return parse_mask_edits(read_file(path), path.string());
}

nlohmann::json MaskEditReport::to_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& i : items)
    list.push_back({{"action", i.action}, {"label", i.label}, {"line", i.line}, {"region_voxels", i.region_voxels},
                    {"changed_voxels", i.changed_voxels}});
  return {{"edits", list}, {"changed_voxels", changed_voxels}};
}

MaskEditReport apply_mask_edits(LabelMap& mask, const MaskEdits& edits, const ImageGeometry& volume_grid,
                                const LabelMap* reference) {
  if (reference && !reference->geometry.same_grid(mask.geometry))
    throw InvalidInputError("mask edits: the reference mask's grid differs from the mask's");
  const IndexBox mb = box_in(volume_grid, mask.geometry);
  const auto& vd = volume_grid.dims;
  // The volume's extent in mm (voxel centres), for messages and checks.
  const glm::dvec3 first = volume_grid.index_to_physical(glm::dvec3(0.0));
  const glm::dvec3 last = volume_grid.index_to_physical(glm::dvec3(vd[0] - 1, vd[1] - 1, vd[2] - 1));
  const glm::dvec3 lo_mm = glm::min(first, last), hi_mm = glm::max(first, last);
  MaskEditReport report;
  for (std::size_t e = 0; e < edits.edits.size(); ++e) {
    const MaskEdit& m = edits.edits[e];
    const std::string where = fmt::format("{}:{}: edits[{}]", edits.source, m.line, e);
    if (m.action == MaskEditAction::keep && !reference)
      throw ConfigError(where + ": 'keep' restores from a reference mask, and none is given here");
    // Region in volume voxel index space: an index box to scan and a per-voxel test.
    glm::dvec3 ilo, ihi;
    if (m.is_box) {
      if (m.frame == MaskEditFrame::voxel) {
        for (int a = 0; a < 3; ++a)
          if (m.box_max[a] < 0 || m.box_min[a] > static_cast<double>(vd[a] - 1))
            throw InvalidInputError(fmt::format("{}.box: voxel range [{}, {}] along {} lies outside the volume (0 … {})",
                                                where, m.box_min[a], m.box_max[a], "ijk"[a], vd[a] - 1));
        ilo = m.box_min;
        ihi = m.box_max;
      } else {
        for (int a = 0; a < 3; ++a)
          if (m.box_max[a] < lo_mm[a] || m.box_min[a] > hi_mm[a])
            throw InvalidInputError(fmt::format("{}.box: {} range [{}, {}] mm lies outside the volume ({:.2f} … {:.2f} mm)",
                                                where, "xyz"[a], m.box_min[a], m.box_max[a], lo_mm[a], hi_mm[a]));
        const glm::dvec3 a = volume_grid.physical_to_index(m.box_min), b = volume_grid.physical_to_index(m.box_max);
        ilo = glm::min(a, b);
        ihi = glm::max(a, b);
      }
    } else {
      double k0 = m.slice_lo, k1 = m.slice_hi;
      if (m.frame == MaskEditFrame::lps_mm) {
        if (m.slice_hi < lo_mm.z || m.slice_lo > hi_mm.z)
          throw InvalidInputError(fmt::format("{}.slices: z range [{}, {}] mm lies outside the volume ({:.2f} … {:.2f} mm)",
                                              where, m.slice_lo, m.slice_hi, lo_mm.z, hi_mm.z));
        const double a = volume_grid.physical_to_index(glm::dvec3(first.x, first.y, m.slice_lo)).z;
        const double b = volume_grid.physical_to_index(glm::dvec3(first.x, first.y, m.slice_hi)).z;
        k0 = std::min(a, b);
        k1 = std::max(a, b);
      } else if (m.slice_lo < 0 || m.slice_hi > static_cast<double>(vd[2] - 1)) {
        throw InvalidInputError(fmt::format("{}.slices: [{}, {}] is outside the volume's axial slices (0 … {})", where,
                                            m.slice_lo, m.slice_hi, vd[2] - 1));
      }
      ilo = {0, 0, k0};
      ihi = {static_cast<double>(vd[0] - 1), static_cast<double>(vd[1] - 1), k1};
    }
    MaskEditReport::Item item{action_name(m.action), m.label, m.line, 0, 0};
    const auto& md = mask.geometry.dims;
    std::array<std::int64_t, 3> from{}, to{};
    for (int a = 0; a < 3; ++a) {
      from[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil(ilo[a] - 1e-9)) - mb.lo[a]);
      to[a] = std::min<std::int64_t>(md[a] - 1, static_cast<std::int64_t>(std::floor(ihi[a] + 1e-9)) - mb.lo[a]);
    }
    for (std::int64_t k = from[2]; k <= to[2]; ++k)
      for (std::int64_t j = from[1]; j <= to[1]; ++j)
        for (std::int64_t i = from[0]; i <= to[0]; ++i) {
          if (!m.is_box) {
            glm::dvec2 p;
            if (m.frame == MaskEditFrame::voxel) {
              p = {static_cast<double>(i + mb.lo[0]), static_cast<double>(j + mb.lo[1])};
            } else {
              const glm::dvec3 q = mask.geometry.index_to_physical(glm::dvec3(i, j, k));
              p = {q.x, q.y};
            }
            if (!inside_polygon(m.polygon, p)) continue;
          }
          ++item.region_voxels;
          const std::size_t n = mask.geometry.linear_index(i, j, k);
          const std::uint8_t want = m.action == MaskEditAction::erase ? 0
                                    : m.action == MaskEditAction::add ? 1
                                                                      : (reference->voxels[n] ? 1 : 0);
          if ((mask.voxels[n] != 0) != (want != 0)) ++item.changed_voxels;
          mask.voxels[n] = want;
        }
    report.changed_voxels += item.changed_voxels;
    report.items.push_back(item);
  }
  return report;
}

}  // namespace ivorybill::volume
