#include "rig/rule_joints.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "rig/vertebral_column.h"

namespace ivorybill::rig {
namespace {

using glm::dmat3;
using glm::dvec3;

// Voxel centres of one bone (mm LPS), from its bounding box.
std::vector<dvec3> voxel_centres(const BoneSeparationResult& sep, const SeparatedBone& b) {
  const ImageGeometry& g = sep.labels.geometry;
  std::vector<dvec3> out;
  for (std::int64_t k = b.bbox_min[2]; k <= b.bbox_max[2]; ++k)
    for (std::int64_t j = b.bbox_min[1]; j <= b.bbox_max[1]; ++j)
      for (std::int64_t i = b.bbox_min[0]; i <= b.bbox_max[0]; ++i)
        if (sep.labels.voxels[g.linear_index(i, j, k)] == b.label) out.push_back(g.index_to_physical(dvec3(i, j, k)));
  return out;
}

class Placer {
 public:
  explicit Placer(const BoneSeparationResult& sep) : sep_(sep) {
    const dvec3 s = sep.labels.geometry.spacing;
    quantisation_ = dmat3(0.0);
    for (int a = 0; a < 3; ++a) quantisation_[a][a] = s[a] * s[a] / 12.0;
    voxel_ = std::cbrt(s.x * s.y * s.z);
  }

  CentreEstimate missing(const std::string& joint, const std::string& reason) const {
    CentreEstimate e;
    e.joint = joint;
    e.method = "rule";
    e.reason = joint + ": " + reason;
    e.covariance = dmat3(unidentified_variance_mm2);
    return e;
  }
  CentreEstimate at(const std::string& joint, const std::string& method, const dvec3& p, const dmat3& cov) const {
    CentreEstimate e;
    e.joint = joint;
    e.method = method;
    e.identifiable = true;
    e.centre = p;
    e.covariance = cov + quantisation_;
    return e;
  }

  // Where `parent` and `child` meet (see the header).
  // `condyle`: the centre lies inside a condyle (a hinge or ball), up to the thinner bone's radius from where the
  // surfaces meet; else (vertebrae) on the meeting surface itself.
  CentreEstimate meeting(const std::string& joint, const std::string& parent, const std::string& child,
                         bool condyle = false) const {
    const SeparatedBone* a = sep_.find(parent);
    const SeparatedBone* b = sep_.find(child);
    if (!a || !b) return missing(joint, fmt::format("{} not found in the bone mask", !a ? parent : child));
    // Each voxel's closest partner across, searched within `reach` (a window of the label map about it, so a
    // large bone costs its voxels near the other one, not the product of the two counts); the pairs within a
    // voxel of the closest distance meet. Nothing within reach: a gap, and the child's end cap.
    const double reach = 2.0 * voxel_ + glm::length(sep_.labels.geometry.spacing);
    std::vector<std::pair<double, dvec3>> pairs;
    closest_partners(*a, *b, reach, pairs);
    closest_partners(*b, *a, reach, pairs);
    if (pairs.empty()) return child_end(joint, *a, *b, reach);
    double closest = std::numeric_limits<double>::infinity();
    for (const auto& pr : pairs) closest = std::min(closest, pr.first);
    dvec3 mean(0.0);
    int n = 0;
    for (const auto& [d, mid] : pairs)
      if (d <= closest + voxel_) mean += mid, ++n;
    mean /= static_cast<double>(n);
    dmat3 spread(0.0);  // the meeting area's spread: the joint is somewhere on it
    for (const auto& [d, mid] : pairs)
      if (d <= closest + voxel_) spread += glm::outerProduct(mid - mean, mid - mean);
    // The child hangs from the joint by one of its ends: a meeting at its middle is no joint (misnamed pieces,
    // a fragment of another bone lying along it).
    const double t = glm::dot(mean - b->centroid, b->main_axis) / std::max(b->length_mm, voxel_);
    if (std::abs(t) < 0.25)
      return missing(joint,
                     fmt::format("{} meets {} at its middle ({:.2f} of its length from its centre, 0.25 needed): "
                                 "no joint end; the pieces may be misnamed",
                                 parent, child, std::abs(t)));
    // Across a gap, the joint is anywhere within it.
    const double r = condyle ? std::min(radius(*a), radius(*b)) : 0.0;
    return at(joint, fmt::format("meeting of {} and {}", parent, child), mean,
              spread / static_cast<double>(n) + dmat3(r * r + 0.25 * closest * closest));
  }

  // For each voxel of `from` within `reach` (mm) of a voxel of `to`: the distance to the closest one and the
  // midpoint between them.
  void closest_partners(const SeparatedBone& from, const SeparatedBone& to, double reach,
                        std::vector<std::pair<double, dvec3>>& out) const {
    const ImageGeometry& g = sep_.labels.geometry;
    std::array<std::int64_t, 3> w{}, lo{}, hi{};
    for (int ax = 0; ax < 3; ++ax) {
      w[ax] = static_cast<std::int64_t>(std::ceil(reach / g.spacing[ax]));
      lo[ax] = std::max(from.bbox_min[ax], to.bbox_min[ax] - w[ax]);
      hi[ax] = std::min(from.bbox_max[ax], to.bbox_max[ax] + w[ax]);
    }
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
          if (sep_.labels.voxels[g.linear_index(i, j, k)] != from.label) continue;
          const dvec3 p = g.index_to_physical(dvec3(i, j, k));
          double best = reach;
          dvec3 q(0.0);
          bool found = false;
          for (std::int64_t c = std::max<std::int64_t>(0, k - w[2]); c <= std::min(g.dims[2] - 1, k + w[2]); ++c)
            for (std::int64_t b = std::max<std::int64_t>(0, j - w[1]); b <= std::min(g.dims[1] - 1, j + w[1]); ++b)
              for (std::int64_t a = std::max<std::int64_t>(0, i - w[0]); a <= std::min(g.dims[0] - 1, i + w[0]); ++a) {
                if (sep_.labels.voxels[g.linear_index(a, b, c)] != to.label) continue;
                const dvec3 t = g.index_to_physical(dvec3(a, b, c));
                if (const double d = glm::length(t - p); d <= best) best = d, q = t, found = true;
              }
          if (found) out.push_back({best, 0.5 * (p + q)});
        }
  }

  // A bone's mean radius, as a rod of its volume and length; never under a voxel.
  double radius(const SeparatedBone& b) const {
    return std::max(voxel_, std::sqrt(b.volume_mm3 / (3.14159265358979 * std::max(b.length_mm, voxel_))));
  }
  // The child's end cap toward the parent.
  CentreEstimate child_end(const std::string& joint, const SeparatedBone& parent, const SeparatedBone& child,
                           double gap) const {
    return end_cap(joint, child, -away_from(child, parent),
                   fmt::format("end cap of {} toward {} (a gap of more than {:.1f} mm)", child.name, parent.name, gap));
  }
  // The centroid of the bone's voxels within a radius (from its volume and length) of its extreme along
  // `direction`, sd that radius.
  CentreEstimate end_cap(const std::string& joint, const SeparatedBone& bone, const dvec3& direction,
                         const std::string& method) const {
    const std::vector<dvec3> pc = voxel_centres(sep_, bone);
    double extreme = -std::numeric_limits<double>::infinity();
    for (const dvec3& p : pc) extreme = std::max(extreme, glm::dot(p - bone.centroid, direction));
    const double r = radius(bone);
    dvec3 mean(0.0);
    int n = 0;
    for (const dvec3& p : pc)
      if (glm::dot(p - bone.centroid, direction) >= extreme - r) mean += p, ++n;
    return at(joint, method, mean / static_cast<double>(n), dmat3(r * r));
  }

  // End site: the extreme voxel of `bone` along `direction`, sd two voxels along it (see the header).
  CentreEstimate tip(const std::string& joint, const std::string& bone, const dvec3& direction) const {
    const SeparatedBone* b = sep_.find(bone);
    if (!b) return missing(joint, bone + " not found in the bone mask");
    if (b->length_mm < 3.0 * voxel_)
      return missing(
          joint, fmt::format("{} is {:.1f} mm long, under 3 voxels: no tip at this resolution", bone, b->length_mm));
    dvec3 best(0.0);
    double far = -std::numeric_limits<double>::infinity();
    for (const dvec3& p : voxel_centres(sep_, *b))
      if (const double d = glm::dot(p, direction); d > far) far = d, best = p;
    const double along = 2.0 * voxel_;
    return at(joint, fmt::format("extreme voxel of {}", bone), best,
              along * along * glm::outerProduct(direction, direction));
  }
  // Bone b's main axis signed to point away from bone o (from o's centroid past b's).
  static dvec3 away_from(const SeparatedBone& b, const SeparatedBone& o) {
    return glm::dot(b.main_axis, b.centroid - o.centroid) >= 0.0 ? b.main_axis : -b.main_axis;
  }
  // The end site of `bone` toward (or away from) bone `other`'s centroid, along its main axis.
  CentreEstimate tip_toward(const std::string& joint, const std::string& bone, const std::string& other,
                            bool away = false) const {
    const SeparatedBone* b = sep_.find(bone);
    const SeparatedBone* o = sep_.find(other);
    if (!b || !o) return missing(joint, fmt::format("{} not found in the bone mask", !b ? bone : other));
    return tip(joint, bone, away ? away_from(*b, *o) : -away_from(*b, *o));
  }
  CentreEstimate tip_away(const std::string& joint, const std::string& bone, const std::string& from) const {
    return tip_toward(joint, bone, from, true);
  }
  // The alular digit's direction toward the hand's wrist end: the end of the carpometacarpus nearer to an end
  // of the ulna (a folded hand lies back along the forearm, so the bones' centroids tell nothing). The digit
  // lies along the hand's leading edge, touching it over its length: its joint is its end toward the wrist.
  // (Its other end gives no tip: 7.7 voxels off on the tiny phantom's true bones, the digit being 10 mm long.)
  // Empty, with the reason, when a bone is missing.
  std::optional<dvec3> alula_toward_wrist(const std::string& s, std::string& why) const {
    const SeparatedBone* digit = sep_.find(s + "alular_digit");
    const SeparatedBone* hand = sep_.find(s + "carpometacarpus");
    const SeparatedBone* ulna = sep_.find(s + "ulna");
    if (!ulna) ulna = sep_.find(s + "radioulna");  // a forearm in one piece
    if (!digit || !hand || !ulna) {
      why = fmt::format("{} not found in the bone mask", !digit  ? s + "alular_digit"
                                                         : !hand ? s + "carpometacarpus"
                                                                 : s + "ulna");
      return std::nullopt;
    }
    const auto end = [](const SeparatedBone& b, double sign) {
      return b.centroid + sign * 0.5 * b.length_mm * b.main_axis;
    };
    double best = std::numeric_limits<double>::infinity(), wrist_sign = 1.0;
    for (double hs : {-1.0, 1.0})
      for (double us : {-1.0, 1.0})
        if (const double d = glm::length(end(*hand, hs) - end(*ulna, us)); d < best) best = d, wrist_sign = hs;
    return glm::dot(digit->main_axis, wrist_sign * hand->main_axis) >= 0.0 ? digit->main_axis : -digit->main_axis;
  }
  CentreEstimate alula(const std::string& s) const {
    std::string why;
    const auto along = alula_toward_wrist(s, why);
    if (!along) return missing(s + "alula", why);
    return end_cap(s + "alula", *sep_.find(s + "alular_digit"), *along,
                   fmt::format("end cap of {}alular_digit toward the wrist end of the hand", s));
  }

  // The end cap of `bone` away from (toward, `toward`) `other`'s centroid, along its main axis. `beyond`: the
  // joint's centre lies a condyle's radius past this end, and its sd says so (the bone's radius added).
  CentreEstimate end_away(const std::string& joint, const std::string& bone, const std::string& other,
                          bool toward = false, bool beyond = false) const {
    const SeparatedBone* b = sep_.find(bone);
    const SeparatedBone* o = sep_.find(other);
    if (!b || !o) return missing(joint, fmt::format("{} not found in the bone mask", !b ? bone : other));
    CentreEstimate e = end_cap(joint, *b, toward ? -away_from(*b, *o) : away_from(*b, *o),
                               fmt::format("end cap of {} {} {}", bone, toward ? "toward" : "away from", other));
    if (beyond) e.covariance += dmat3(radius(*b) * radius(*b));
    return e;
  }
  // The knee: at the femur's distal condyles (its end cap away from the hip) when that end reaches the
  // tibiotarsus's proximal end; else (the femur's distal part missing from the mask, its end cap far from the
  // tibiotarsus) at the tibiotarsus's proximal end, which lies a condyle's radius beyond the knee's centre.
  static CentreEstimate knee(const CentreEstimate& from_femur, CentreEstimate from_tibiotarsus, double max_gap) {
    if (!from_tibiotarsus.identifiable ||
        (from_femur.identifiable && glm::length(from_femur.centre - from_tibiotarsus.centre) <= max_gap))
      return from_femur;
    if (from_femur.identifiable)
      from_tibiotarsus.method +=
          fmt::format(" (the femur's distal end cap lies {:.1f} mm from it: its distal part is not in the mask)",
                      glm::length(from_femur.centre - from_tibiotarsus.centre));
    return from_tibiotarsus;
  }

  // The sacrum: the synsacrum's cross-section level with the hips along its own long axis (the pelvis, fused
  // with it, turns about the hip axis; the body's axis is tilted by a raised head), the centroid of its voxels
  // within a voxel of that level; sd along the axis the hips' own, dorsoventrally the plate's spread, laterally
  // half a voxel. Without a hip, where the thoracic spine meets the synsacrum.
  CentreEstimate sacrum(const std::vector<const CentreEstimate*>& hips) const {
    const SeparatedBone* syn = sep_.find("synsacrum");
    std::vector<const CentreEstimate*> found;
    for (const CentreEstimate* h : hips)
      if (h->identifiable) found.push_back(h);
    if (!syn || found.empty()) return meeting("sacrum", "thoracic_spine", "synsacrum");
    const dvec3 a = syn->main_axis;
    double level = 0.0, var = 0.0;
    for (const CentreEstimate* h : found)
      level += glm::dot(h->centre - syn->centroid, a), var += glm::dot(a, h->covariance * a);
    level /= static_cast<double>(found.size()), var /= static_cast<double>(found.size());
    std::vector<dvec3> slab;
    dvec3 mean(0.0);
    for (const dvec3& p : voxel_centres(sep_, *syn))
      if (std::abs(glm::dot(p - syn->centroid, a) - level) <= voxel_) slab.push_back(p), mean += p;
    if (slab.empty()) return meeting("sacrum", "thoracic_spine", "synsacrum");
    mean /= static_cast<double>(slab.size());
    // Dorsoventrally the joint may lie anywhere in the plate's thickness (its spread); laterally the midline
    // holds it to half a voxel.
    const dvec3 d = glm::normalize(sep_.axes.dorsal - glm::dot(sep_.axes.dorsal, a) * a);
    double var_d = 0.0;
    for (const dvec3& p : slab) var_d += glm::dot(p - mean, d) * glm::dot(p - mean, d);
    var_d /= static_cast<double>(slab.size());
    const dvec3 l = glm::cross(a, d);
    const double lateral = 0.5 * voxel_;
    return at(
        "sacrum", fmt::format("synsacrum level with the hip{} along its axis", found.size() > 1 ? "s" : ""), mean,
        var * glm::outerProduct(a, a) + var_d * glm::outerProduct(d, d) + lateral * lateral * glm::outerProduct(l, l));
  }

  // neck_1 ... neck_n and the head along a one-piece neck.
  std::vector<CentreEstimate> along_neck(int n) const {
    const SeparatedBone* neck = sep_.find("neck");
    const ColumnLevels lv = column_levels(sep_.labels, neck->label, sep_.axes.anterior, sep_.axes.left);
    std::vector<int> idx;
    std::vector<double> widths;
    for (std::size_t l = 0; l < lv.voxels.size(); ++l)
      if (lv.voxels[l] > 0) idx.push_back(static_cast<int>(l)), widths.push_back(lv.width_mm[l]);
    std::vector<CentreEstimate> out;
    if (idx.size() < 4) {
      for (int i = 1; i <= n; ++i)
        out.push_back(missing(fmt::format("neck_{}", i), "the neck bone is too short for a centreline"));
      out.push_back(missing("head", "the neck bone is too short for a centreline"));
      return out;
    }
    std::nth_element(widths.begin(), widths.begin() + static_cast<std::ptrdiff_t>(widths.size() / 2), widths.end());
    const double neck_radius = 0.5 * widths[widths.size() / 2];
    // The centreline at arc s: the level centroids within one step of s, averaged (a slab's centroid wanders
    // by a fraction of a voxel with the staircase).
    const auto line_at = [&](double s, dvec3* tangent) {
      dvec3 sum(0.0);
      double w = 0.0;
      for (int l : idx) {
        const double d = std::abs(lv.arc_mm[static_cast<std::size_t>(l)] - s);
        if (d <= lv.step_mm)
          sum += lv.centre[static_cast<std::size_t>(l)] * (lv.step_mm - d + 1e-9), w += lv.step_mm - d + 1e-9;
      }
      if (tangent) {
        const auto nearest = [&](double t) {
          int best = idx.front();
          for (int l : idx)
            if (std::abs(lv.arc_mm[static_cast<std::size_t>(l)] - t) <
                std::abs(lv.arc_mm[static_cast<std::size_t>(best)] - t))
              best = l;
          return lv.centre[static_cast<std::size_t>(best)];
        };
        const dvec3 d = nearest(s + 2.0 * lv.step_mm) - nearest(s - 2.0 * lv.step_mm);
        *tangent = glm::length(d) > 0.0 ? glm::normalize(d) : sep_.axes.anterior;
      }
      return sum / w;
    };
    const double s_head = std::min(neck_radius, lv.arc_mm[static_cast<std::size_t>(idx.back())]);
    const double s_base =
        lv.arc_mm[static_cast<std::size_t>(idx.back())] + 0.5 * lv.step_mm;  // where the thorax begins
    const double spacing = (s_base - s_head) / n;
    const double across = 0.5 * lv.step_mm;
    const auto cov = [&](const dvec3& t, double along) {
      return along * along * glm::outerProduct(t, t) + across * across * (dmat3(1.0) - glm::outerProduct(t, t));
    };
    for (int i = 1; i <= n; ++i) {
      const double s = s_base - (i - 1) * spacing;
      dvec3 t;
      const dvec3 p = line_at(std::min(s, s_base - 0.5 * lv.step_mm), &t);
      const double along = i == 1 ? lv.step_mm : spacing / std::sqrt(12.0);
      out.push_back(at(fmt::format("neck_{}", i),
                       i == 1 ? "neck centreline: where it meets the thoracic spine"
                              : fmt::format("neck centreline: {} of {} equal arcs from the thoracic spine", i - 1, n),
                       p, cov(t, along)));
    }
    dvec3 t;
    const dvec3 p = line_at(s_head, &t);
    out.push_back(at("head", fmt::format("neck centreline: the anterior end's cap centre ({:.1f} mm in)", s_head), p,
                     cov(t, lv.step_mm)));
    return out;
  }

 private:
  const BoneSeparationResult& sep_;
  dmat3 quantisation_{0.0};
  double voxel_ = 1.0;
};

}  // namespace

std::vector<CentreEstimate> rule_joint_centres(const BoneSeparationResult& sep, const RuleJointOptions& o) {
  const Placer place(sep);
  std::vector<CentreEstimate> out;
  const int n = o.neck_joints;
  if (sep.find("neck")) {
    out = place.along_neck(n);
  } else if (o.cervical_count == n) {
    for (int i = 1; i <= n; ++i) {
      const std::string from = i == 1 ? "thoracic_spine" : fmt::format("cervical_{}", i - 1);
      out.push_back(place.meeting(fmt::format("neck_{}", i), from, fmt::format("cervical_{}", i)));
    }
    out.push_back(place.meeting("head", fmt::format("cervical_{}", n), "skull"));
  } else {
    for (int i = 1; i <= n; ++i)
      out.push_back(
          place.missing(fmt::format("neck_{}", i),
                        fmt::format("no 'neck' bone, and {} separate cervical vertebrae cannot carry {} neck joints",
                                    o.cervical_count, n)));
    out.push_back(place.missing("head", "no 'neck' bone and no separate cervical vertebrae"));
  }
  const BodyAxes& ax = sep.axes;
  // The leg's long bones are long: a piece shorter than min_long_bone_fraction of the body named femur or
  // tibiotarsus is a fragment of the hollow shaft (sample phantom: a 6 mm piece of a 38 mm femur), and a
  // joint placed on it would be a confident error (a knee 38 mm off).
  const auto leg = [&](const std::string& joint, std::vector<std::string> bones, auto&& rule) {
    for (const std::string& b : bones)
      if (!sep.find(b)) return place.missing(joint, b + " not found in the bone mask");
    for (const std::string& b : bones)
      if (const SeparatedBone* f = sep.find(b); f->length_mm < o.min_long_bone_fraction * ax.body_length_mm)
        return place.missing(joint,
                             fmt::format("{} is {:.1f} mm long, under {:.0f} % of the body ({:.1f} mm): a fragment, "
                                         "not the whole bone",
                                         b, f->length_mm, 100.0 * o.min_long_bone_fraction,
                                         o.min_long_bone_fraction * ax.body_length_mm));
    return rule();
  };
  const CentreEstimate l_hip =
      leg("l_hip", {"l_femur"}, [&] { return place.meeting("l_hip", "synsacrum", "l_femur", true); });
  const CentreEstimate r_hip =
      leg("r_hip", {"r_femur"}, [&] { return place.meeting("r_hip", "synsacrum", "r_femur", true); });
  out.push_back(place.sacrum({&l_hip, &r_hip}));
  out.push_back(place.meeting("tail_base", "synsacrum", "pygostyle"));
  out.push_back(place.tip("bill_tip", "skull", ax.anterior));
  out.push_back(place.tip("tail_tip", "pygostyle", -ax.anterior));
  out.push_back(place.tip("furcula_apex", "furcula", -ax.dorsal));
  for (const std::string s : {"l_", "r_"}) {
    out.push_back(place.meeting(s + "digit", s + "carpometacarpus", s + "major_digit", true));
    out.push_back(place.tip_away(s + "wingtip", s + "major_digit", s + "carpometacarpus"));
    // The alular digit lies along the hand's leading edge, meeting it over its length: its joint is at its end
    // toward the wrist.
    out.push_back(place.alula(s));
    out.push_back(place.tip_toward(s + "coracoid_foot", s + "coracoid", "sternum"));
    out.push_back(place.tip(s + "scapula_tip", s + "scapula", -ax.anterior));  // the blade points back
    const std::string femur = s + "femur", tibio = s + "tibiotarsus", tmt = s + "tarsometatarsus";
    out.push_back(s == "l_" ? l_hip : r_hip);
    out.push_back(
        place.knee(leg(s + "knee", {femur, tibio}, [&] { return place.end_away(s + "knee", femur, "synsacrum"); }),
                   leg(s + "knee", {tibio}, [&] { return place.end_away(s + "knee", tibio, "synsacrum", true, true); }),
                   o.max_knee_gap_mm));
    out.push_back(leg(s + "ankle", {tibio, tmt}, [&] { return place.meeting(s + "ankle", tibio, tmt, true); }));
    out.push_back(leg(s + "foot", {tibio, tmt}, [&] { return place.end_away(s + "foot", tmt, tibio); }));
    for (int t = 1; t <= 4; ++t)
      out.push_back(place.tip_away(fmt::format("{}toe_{}_tip", s, t), fmt::format("{}toe_{}", s, t), tmt));
  }
  return out;
}

}  // namespace ivorybill::rig
