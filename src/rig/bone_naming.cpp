#include "rig/bone_naming.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numbers>

#include <fmt/format.h>

namespace ivorybill::rig {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A limb piece shorter than this fraction of its bone's proportion of the body is a fragment (implausible_as).
// Half: proportions differ by a fifth between birds (the phantom family's range), and a thin bone at coarse voxels
// loses up to about a quarter of its length at its ends (0.8 x 0.75 = 0.6), with a margin. Over the phantom family
// 0.4 named 22 more fragments, nearly all wrongly (a tarsometatarsus taken for the tibiotarsus, toes for the
// tarsometatarsus); 0.6 loses a bone of the sample phantom's spread pose.
constexpr double kShortest = 0.5;
// A tarsometatarsus's piece is at least this many times as long as broad (Namer::implausible_as).
constexpr double kRodRatio = 2.2;
// A piece touching the forearm whose axis turns more than this off it is the hand (Namer::hand_off_forearm).
constexpr double kWristTurnDeg = 30.0;
// The forearm's bones: radius and ulna, or one piece holding both.
constexpr const char* kForearmBones[] = {"radius", "ulna", "radioulna"};

class Namer {
 public:
  Namer(const std::vector<PieceFeatures>& p, const std::vector<std::vector<double>>& gap, double length,
        const BoneNamingOptions& o)
      : p_(p), gap_(gap), L_(length), o_(o) {
    out_.names.assign(p.size(), "");
    out_.reasons.assign(p.size(), "");
    out_.part_of.assign(p.size(), "");
    for (const auto& n : o.reserved) where_[n] = -1;
    for (std::size_t i = 0; i < p.size(); ++i) {
      total_mm3_ += p[i].volume_mm3;
      if (!p[i].fixed_name.empty()) {
        out_.names[i] = p[i].fixed_name;
        out_.reasons[i] = "landmark";
        where_[p[i].fixed_name] = static_cast<int>(i);
      }
    }
  }

  BoneNaming run() {
    axial();
    for (int side : {1, -1}) limbs(side);
    for (std::size_t i = 0; i < p_.size(); ++i)
      if (out_.names[i].empty() && out_.reasons[i].empty()) out_.reasons[i] = "no rule matched";
    return std::move(out_);
  }

 private:
  const PieceFeatures& f(int i) const { return p_[static_cast<std::size_t>(i)]; }
  double a(int i) const { return f(i).body.x; }
  double l(int i) const { return f(i).body.y; }
  double d(int i) const { return f(i).body.z; }
  double vol(int i) const { return f(i).volume_mm3; }
  bool free(int i) const {
    return out_.names[static_cast<std::size_t>(i)].empty() && out_.part_of[static_cast<std::size_t>(i)].empty();
  }
  bool midline(int i) const { return std::abs(l(i)) <= o_.midline_fraction * L_; }
  bool on_side(int i, int side) const { return side * l(i) > o_.midline_fraction * L_; }
  int at(const std::string& name) const {  // -1: no piece (not named, or reserved)
    const auto it = where_.find(name);
    return it == where_.end() ? -1 : it->second;
  }
  bool taken(const std::string& name) const { return where_.count(name) != 0; }
  double dist(int i, int j) const { return glm::length(f(i).body - f(j).body); }  // centroids, mm
  double gap(int i, int j) const {
    if (i < 0 || j < 0) return kInf;
    return gap_[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  }
  double gap_to(int i, const std::vector<int>& set) const {
    double g = kInf;
    for (int j : set) g = std::min(g, gap(i, j));
    return g;
  }

  // Names piece i (if the name is not a landmark's already) when its shape allows it (plausible_as); otherwise the
  // piece keeps no name, says why, and the bone is missing with that reason: a chain stops rather than go on from
  // a fragment or a merged piece.
  void give(int i, const std::string& name, const std::string& reason) {
    if (i < 0 || taken(name)) return;
    if (const std::string why = implausible_as(i, name); !why.empty()) {
      out_.reasons[static_cast<std::size_t>(i)] = reason + ", but " + why;
      miss(name, reason + " is " + why);
      where_[name] = -1;
      return;
    }
    out_.names[static_cast<std::size_t>(i)] = name;
    out_.reasons[static_cast<std::size_t>(i)] = reason;
    where_[name] = i;
  }
  void miss(const std::string& name, const std::string& reason) {
    if (!taken(name)) out_.missing.push_back(name + ": " + reason);
  }
  // "" when piece i's length and build allow it to be bone `name`, else why not. Lengths are fractions of the body
  // length: a limb bone is named only when its piece is at least 0.5 and at most 1.5 times its proportion in a
  // woodpecker (humerus 0.33, radius 0.35, ulna 0.36, carpometacarpus 0.19, femur 0.19, tibiotarsus 0.29,
  // tarsometatarsus 0.15, major digit 0.10 of the 198 mm skeleton of the bundled specimen; docs/references.md, "Wing
  // bone lengths"): a shorter piece is a fragment, a longer one holds more than one bone. The humerus, femur, radius,
  // ulna and major digit have no shortest length: their rules take the piece at the shoulder, the largest at the hip,
  // the pieces at the elbow and the piece beyond the hand, and a fragment there is that bone's (the humeral or femoral
  // head, which places the ball joint; a radius broken to 4.6 mm at 1 mm voxels on the sample phantom's noise seed 5;
  // an olecranon cut off the ulna). The radioulna (both forearm bones in one piece) takes the ulna's proportion and
  // has a shortest length: one fragment alone at the elbow is no whole forearm (over the phantom family, a 34 mm piece
  // of 0.13 of the body). The scapula is a blade: its volume is at most 0.22 of its length squared (0.12 in the
  // specimen; a humerus along the column 0.39).
  static const std::map<std::string, double>& proportion() {
    static const std::map<std::string, double> p = {
        {"humerus", 0.33},     {"radius", 0.35},          {"ulna", 0.36},
        {"radioulna", 0.36},   {"carpometacarpus", 0.19}, {"femur", 0.19},
        {"tibiotarsus", 0.29}, {"tarsometatarsus", 0.15}, {"major_digit", 0.10}};
    return p;
  }
  static std::string unsided(const std::string& name) {
    return name.size() > 2 && name[1] == '_' ? name.substr(2) : name;
  }
  // Piece i is shorter than kShortest of bone `name`'s proportion of the body (see implausible_as): a fragment.
  bool fragment_for(int i, const std::string& name) const {
    const auto it = proportion().find(unsided(name));
    return it != proportion().end() && f(i).length_mm / L_ < kShortest * it->second;
  }
  std::string implausible_as(int i, const std::string& name) const {
    const std::string bone = unsided(name);
    const double length = f(i).length_mm, fraction = length / L_;
    if (const auto it = proportion().find(bone); it != proportion().end()) {
      // Bones whose rules take the piece at their joint have no shortest length (see above).
      const bool any_length =
          bone == "humerus" || bone == "femur" || bone == "radius" || bone == "ulna" || bone == "major_digit";
      if (!any_length && fraction < kShortest * it->second)
        return fmt::format("{:.0f} mm long, {:.2f} of the body: a fragment (a {} is at least {:.2f})", length, fraction,
                           bone, kShortest * it->second);
      if (fraction > 1.5 * it->second)
        return fmt::format("{:.0f} mm long, {:.2f} of the body: more than one bone (a {} is at most {:.2f})", length,
                           fraction, bone, 1.5 * it->second);
    }
    // The tarsometatarsus is a rod; the toes, when the separation leaves them one piece without it (the
    // tarsometatarsus merged into the tibiotarsus's piece, or broken up), spread in a fan about as broad as long.
    // Over the phantom family's feet the length / breadth of the toes' pieces is 1.6-2.5 (median 1.8) and of the
    // tarsometatarsi 2.4-8.4, the lowest with toes merged into it.
    if (bone == "tarsometatarsus" && f(i).breadth_mm > 0.0 && length < kRodRatio * f(i).breadth_mm)
      return fmt::format(
          "{:.0f} mm long and {:.0f} mm broad: a fan, not a rod (toes without the tarsometatarsus; a "
          "tarsometatarsus is at least {} times as long as broad)",
          length, f(i).breadth_mm, kRodRatio);
    if (bone == "scapula" && vol(i) > 0.22 * length * length)
      return fmt::format(
          "{:.0f} mm3 over {:.0f} mm is no blade (volume / length^2 {:.2f}, a scapula's is at most 0.22)", vol(i),
          length, vol(i) / (length * length));
    return "";
  }
  // The free piece minimising key among those passing keep; -1 when none.
  int best(const std::function<bool(int)>& keep, const std::function<double(int)>& key) const {
    int b = -1;
    double bk = kInf;
    for (int i = 0; i < static_cast<int>(p_.size()); ++i)
      if (free(i) && keep(i) && key(i) < bk) b = i, bk = key(i);
    return b;
  }
  // Free pieces passing keep, by increasing key.
  std::vector<int> ranked(const std::function<bool(int)>& keep, const std::function<double(int)>& key) const {
    std::vector<int> r;
    for (int i = 0; i < static_cast<int>(p_.size()); ++i)
      if (free(i) && keep(i)) r.push_back(i);
    std::stable_sort(r.begin(), r.end(), [&](int x, int y) { return key(x) < key(y); });
    return r;
  }

  void axial() {
    // Skull: the most anterior midline piece that is not a speck (0.5 % of the skeleton: the braincase and
    // bill of any bird are far above that; a stray fragment of the bill tip is below).
    if (!taken("skull")) {
      const int tip =
          best([&](int i) { return midline(i) && vol(i) >= 0.005 * total_mm3_; }, [&](int i) { return -a(i); });
      // A skull in parts (the bill's tip cut from the braincase at a thickness jump): the largest midline piece
      // touching the most anterior one and lying in the head's end of the body (its front quarter: not the neck and
      // column, which touch the skull too when the atlas joint shows no gap) is its main part, and the tip joins it.
      // A head held low and forward puts that part below the sternum, where the sternum's rule would take it (a
      // phantom family variant's solid bone: a 1610 mm3 braincase 14 mm more ventral than the sternum).
      // A tip apart from the braincase (a bill's fragment with a gap) is no skull either: the largest midline piece
      // whose centre lies within a tenth of the body of the tip's is (a phantom family variant: a 97 mm3 piece 4 mm
      // ahead of the 1166 mm3 skull took its name, and the skull, held low, the sternum's).
      int s = tip;
      bool touching = false;
      for (int i = 0; tip >= 0 && i < static_cast<int>(p_.size()); ++i) {
        if (i == tip || !free(i) || !midline(i) || vol(i) <= vol(s)) continue;
        const bool touches = gap(i, tip) < o_.touch_mm && a(i) >= 0.25 * L_;
        if (touches || a(tip) - a(i) <= 0.1 * L_) s = i, touching = touches;
      }
      if (s < 0) {
        miss("skull", "no midline piece of 0.5 % of the skeleton's volume");
      } else if (s == tip) {
        give(s, "skull", "most anterior sizeable midline piece");
      } else if (!touching) {
        give(s, "skull", "largest midline piece near the most anterior sizeable one");
      } else {
        give(s, "skull", "largest piece touching the most anterior sizeable midline piece");
        if (at("skull") == s) {
          out_.part_of[static_cast<std::size_t>(tip)] = "skull";
          out_.reasons[static_cast<std::size_t>(tip)] = "fragment of skull (its most anterior part, touching it)";
        }
      }
    }
    const int skull = at("skull");
    if (!taken("pygostyle")) {
      const int p = best([&](int i) { return midline(i) && a(i) < 0; }, [&](int i) { return a(i); });
      if (p >= 0)
        give(p, "pygostyle", "most posterior midline piece");
      else
        miss("pygostyle", "no midline piece posterior of the body centre");
    }
    double largest_midline = 0;
    for (int i = 0; i < static_cast<int>(p_.size()); ++i)
      if (free(i) && midline(i)) largest_midline = std::max(largest_midline, vol(i));
    if (!taken("sternum")) {
      const int s =
          best([&](int i) { return midline(i) && vol(i) >= 0.2 * largest_midline; }, [&](int i) { return d(i); });
      if (s >= 0)
        give(s, "sternum", "most ventral large midline piece");
      else
        miss("sternum", "no large midline piece");
    }
    // Fragments of the sternum: large midline pieces touching it (a keel or plate split off at a constriction:
    // sample phantom, 1573 mm3 beside its 4205 left unnamed), before the column is sought dorsal of it.
    absorb_touching("sternum");
    const int sternum = at("sternum");
    // The vertebral column: the largest remaining midline piece dorsal of the sternum and posterior of the skull that
    // is long beside its bulk (length^3 / volume at least 5: a thoracic spine is about 100, a synsacrum's plate 15,
    // a braincase split from the bill, a ball, 2).
    const double sternum_d = sternum >= 0 ? d(sternum) : -kInf;
    const auto column_like = [&](int i) {
      return midline(i) && d(i) > sternum_d && (skull < 0 || a(i) < a(skull)) &&
             std::pow(f(i).length_mm, 3.0) >= 5.0 * vol(i);
    };
    int column = at("thoracic_spine");
    if (column < 0) column = best(column_like, [&](int i) { return -vol(i); });
    if (column < 0) {
      miss("thoracic_spine", "no midline piece dorsal of the sternum");
      miss("synsacrum", "no midline piece dorsal of the sternum");
      return;
    }
    column_ = column;
    const double mid_d = sternum >= 0 ? 0.5 * (d(column) + sternum_d) : d(column) - 0.1 * L_;
    if (!taken("furcula")) {
      const int fu = best(
          [&](int i) {
            return i != column && midline(i) && d(i) < mid_d && (sternum < 0 || a(i) > a(sternum)) &&
                   (sternum < 0 || skull < 0 || dist(i, sternum) < dist(i, skull));
          },
          [&](int i) { return -vol(i); });
      if (fu >= 0)
        give(fu, "furcula",
             "midline piece anterior of the sternum, ventral of the column, nearer to the sternum than to "
             "the skull");
      else
        miss("furcula", "no midline piece anterior of the sternum and ventral of the column");
    }
    // The second large dorsal midline piece: thoracic spine and synsacrum told apart by position.
    const int other =
        best([&](int i) { return i != column && column_like(i) && d(i) >= mid_d && vol(i) >= 0.25 * vol(column); },
             [&](int i) { return -vol(i); });
    if (free(column)) {
      if (other >= 0) {
        const bool column_posterior = a(column) < a(other);
        give(column_posterior ? column : other, "synsacrum", "posterior of the two large dorsal midline pieces");
        give(column_posterior ? other : column, "thoracic_spine", "anterior of the two large dorsal midline pieces");
      } else {
        give(column, "thoracic_spine", "largest dorsal midline piece");
        miss("synsacrum", "not separated from the thoracic spine (no second large dorsal midline piece)");
      }
    } else if (other >= 0 && !taken("synsacrum") && a(other) < a(column)) {
      give(other, "synsacrum", "large dorsal midline piece posterior of the thoracic spine");
    }
    const int spine = at("thoracic_spine") >= 0 ? at("thoracic_spine") : column;
    hip_ = at("synsacrum") >= 0 ? at("synsacrum") : spine;
    // Cervical vertebrae: the midline pieces between the thoracic spine's anterior end and the skull.
    const double neck_start = a(spine) + 0.4 * f(spine).length_mm * std::abs(f(spine).axis_body.x);
    const double neck_end = skull >= 0 ? a(skull) : kInf;
    std::vector<int> neck =
        ranked([&](int i) { return midline(i) && d(i) >= mid_d && a(i) > neck_start && a(i) < neck_end; },
               [&](int i) { return a(i); });
    const int n = o_.cervical_count;
    // Vertebrae of one neck are alike: pieces whose volumes differ more than 4 times hold fragments of other bones
    // (a skull split in three) or merged vertebrae, and are not numbered.
    double smallest = kInf, largest = 0.0;
    for (int i : neck) smallest = std::min(smallest, vol(i)), largest = std::max(largest, vol(i));
    if (static_cast<int>(neck.size()) == n && largest > 4.0 * smallest) {
      for (int i : neck)
        out_.reasons[static_cast<std::size_t>(i)] =
            fmt::format("neck piece, but the {} neck pieces differ {:.0f} times in volume", n, largest / smallest);
      for (int k = 1; k <= n; ++k)
        miss(fmt::format("cervical_{}", k), fmt::format("the {} neck pieces differ {:.0f} times in volume (vertebrae "
                                                        "are alike: fragments of other bones among them)",
                                                        n, largest / smallest));
    } else if (static_cast<int>(neck.size()) == n) {
      for (int k = 0; k < n; ++k)
        give(neck[static_cast<std::size_t>(k)], fmt::format("cervical_{}", k + 1),
             fmt::format("neck piece {} of {} from the thoracic spine", k + 1, n));
    } else {
      for (int i : neck)
        out_.reasons[static_cast<std::size_t>(i)] = fmt::format(
            "neck piece, but the neck splits into {} pieces and {} cervical vertebrae are expected", neck.size(), n);
      for (int k = 1; k <= n; ++k)
        miss(fmt::format("cervical_{}", k),
             fmt::format("the neck splits into {} pieces, {} expected (vertebrae merged or missing)", neck.size(), n));
    }
    // Fragments of the skull: large midline pieces touching it, split parts of its connected piece (the thickness
    // jump cuts the braincase from the bill: sample phantom, 817 mm3 beside its 1367 left unnamed). After the
    // neck is named, whose vertebrae touch the skull too.
    absorb_touching("skull");
  }

  // Free midline pieces touching bone `name` (touch_mm) and holding at least a quarter of its volume join it as
  // its fragments (part_of). Only direct neighbours, and only large ones: a neck vertebra the naming left
  // unnamed touches the skull too, and the next vertebra it, but each is small beside the skull.
  void absorb_touching(const std::string& name) {
    const int b = at(name);
    if (b < 0 || o_.touch_mm <= 0.0) return;
    for (int i = 0; i < static_cast<int>(p_.size()); ++i) {
      if (!free(i) || !midline(i) || gap(i, b) >= o_.touch_mm || vol(i) < 0.25 * vol(b)) continue;
      out_.part_of[static_cast<std::size_t>(i)] = name;
      out_.reasons[static_cast<std::size_t>(i)] =
          fmt::format("fragment of {} (touches it, {:.0f} % of its volume)", name, 100.0 * vol(i) / vol(b));
    }
  }

  // One side's girdle, wing and leg, each a chain outward from the body.
  void limbs(int side) {
    girdle(side);
    wing(side);
    leg(side);
  }

  // The coracoid (beside the sternum, anterior of it) and the scapula (a blade along the vertebral column).
  void girdle(int side) {
    const std::string s = side > 0 ? "l_" : "r_";
    const int sternum = at("sternum");
    const auto lateral = [&](int i) { return on_side(i, side); };
    const double column_d = column_ >= 0 ? d(column_) : kInf;
    if (!taken(s + "coracoid")) {
      if (sternum < 0) {
        miss(s + "coracoid", "no sternum to start from");
      } else {
        const int c = best(
            [&](int i) {
              // A strut from the shoulder down to the sternum: its axis runs mostly dorso-ventral, and it is at most
              // 1.5 times the sample phantom's 0.17 of the body (a folded forearm reaching past the sternum's front,
              // 0.30 of the body, took the name on a phantom family variant).
              return lateral(i) && a(i) > a(sternum) && d(i) < column_d && gap(i, sternum) <= 2 * o_.max_joint_gap_mm &&
                     std::abs(f(i).axis_body.z) >= 0.5 && f(i).length_mm <= 1.5 * 0.17 * L_;
            },
            // The nearest long one (a tenth of the body, as the scapula; the sample phantom's is 0.17) before any
            // short one: a fragment of the sternum touching it (a phantom family variant: 12 mm, 0.05 of the body,
            // beside the 35 mm coracoid) is nearer. A coracoid in fragments is still found by its nearest.
            [&](int i) { return gap(i, sternum) + (f(i).length_mm < 0.1 * L_ ? 1e6 : 0.0); });
        if (c >= 0)
          give(c, s + "coracoid", "lateral piece anterior of the sternum nearest to it");
        else
          miss(s + "coracoid",
               fmt::format("no lateral piece anterior of the sternum within {} mm of it", 2 * o_.max_joint_gap_mm));
      }
    }
    const int coracoid = at(s + "coracoid");
    if (!taken(s + "scapula")) {
      const double min_d = coracoid >= 0 ? d(coracoid) : -kInf;
      // Along the vertebral column, which the blade lies on, rather than the body axis: a raised head tilts the
      // mask's long axis (35 deg on the sample phantom) and left a scapula merged with coracoid and furcula bits
      // at 0.64 to it, 0.87 to the column (noise seed 4).
      const glm::dvec3 along = column_ >= 0 ? f(column_).axis_body : glm::dvec3(1, 0, 0);
      const int c = best(
          [&](int i) {
            // A blade along the column: long (a tenth of the body), not a fragment that happens to point so.
            return lateral(i) && d(i) > min_d && std::abs(glm::dot(f(i).axis_body, along)) >= 0.7 &&
                   f(i).length_mm >= 0.1 * L_ && gap(i, column_) <= 2 * o_.max_joint_gap_mm;
          },
          [&](int i) { return gap(i, column_); });
      if (c >= 0)
        give(c, s + "scapula", "lateral piece along the vertebral column nearest to it");
      else
        miss(s + "scapula",
             fmt::format("no lateral piece along the vertebral column within {} mm of it", 2 * o_.max_joint_gap_mm));
    }
  }

  // Humerus, forearm, hand and digits outward from the shoulder (the girdle's coracoid and scapula).
  void wing(int side) {
    const std::string s = side > 0 ? "l_" : "r_";
    const auto lateral = [&](int i) { return on_side(i, side); };
    std::vector<int> shoulder;
    for (const char* b : {"coracoid", "scapula"})
      if (at(s + b) >= 0) shoulder.push_back(at(s + b));
    const double g = o_.max_joint_gap_mm;
    const char* wing_beyond[] = {"radius", "ulna", "radioulna", "carpometacarpus", "major_digit", "alular_digit"};
    int humerus = at(s + "humerus");
    if (humerus < 0) {
      if (shoulder.empty()) {
        miss(s + "humerus", "no coracoid or scapula to find the shoulder");
      } else {
        humerus = best([&](int i) { return lateral(i) && gap_to(i, shoulder) <= g; },
                       [&](int i) { return gap_to(i, shoulder); });
        if (humerus >= 0)
          give(humerus, s + "humerus", "lateral piece nearest to the shoulder (coracoid, scapula)");
        else
          miss(s + "humerus", fmt::format("no piece within {} mm of the shoulder (coracoid, scapula)", g));
        humerus = at(s + "humerus");
      }
    }
    if (humerus < 0) {
      for (const char* b : wing_beyond) miss(s + b, "the wing chain stops before it: no humerus");
    } else {
      glm::dvec3 girdle(0.0);
      for (int i : shoulder) girdle += f(i).body;
      girdle /= static_cast<double>(shoulder.size());
      humerus_fragments(side, humerus);
      forearm(side, humerus, girdle);
      const std::vector<int> forearm = forearm_with_fragments(side);
      int cmc = at(s + "carpometacarpus");
      if (cmc < 0 && !forearm.empty()) {
        // A piece touching the forearm is its fragment, unless a bend cut parted them or it turns off it at the
        // wrist (hand_off_forearm). A piece beyond the forearm's end and in line with it (its axis within
        // kWristTurnDeg of the forearm's) is passed over with its reason: a forearm fragment split off with a gap and
        // a hand held straight are not told apart. Over the phantom family, every such nearest piece was a forearm
        // fragment (2-8 deg off), and every hand turned 36-61 deg. A hand folded flat lies beside the forearm.
        // A piece too long for any hand (more than 1.5 times its proportion) is a forearm bone's part split off
        // with a gap (a distal ulna beside a named proximal one): passed over, and the search goes on from it too.
        std::vector<int> reach = forearm;
        const auto near_wrist = [&](int i) {
          return lateral(i) && gap_to(i, reach) <= g &&
                 (gap_to(i, forearm) >= o_.touch_mm || f(i).cut_at_bend || hand_off_forearm(i, side));
        };
        const int axis = longest_forearm_bone(side);
        std::vector<int> passed;  // pieces passed over, not looked at again
        for (bool again = true; again && cmc < 0;) {
          again = false;
          for (int i : ranked(near_wrist, [&](int i) { return gap_to(i, reach); })) {
            if (std::find(passed.begin(), passed.end(), i) != passed.end()) continue;
            passed.push_back(i);
            if (const double turn = axis >= 0 ? axis_angle_deg(i, axis) : 90.0;
                turn < kWristTurnDeg && beyond(i, axis)) {
              out_.reasons[static_cast<std::size_t>(i)] = fmt::format(
                  "nearest piece to the wrist, but beyond the forearm in line with it ({:.0f} deg off its axis): a "
                  "fragment of it or a hand held straight, not told apart",
                  turn);
              continue;
            }
            if (f(i).length_mm / L_ > 1.5 * proportion().at("carpometacarpus")) {
              out_.reasons[static_cast<std::size_t>(i)] = fmt::format(
                  "piece near the wrist {:.0f} mm long, {:.2f} of the body: too long for a hand, a part of the forearm "
                  "split off; the hand is sought beyond it",
                  f(i).length_mm, f(i).length_mm / L_);
              reach.push_back(i);
              again = true;
              break;
            }
            cmc = metacarpals(i, lateral, s + "carpometacarpus");
            break;
          }
        }
        cmc = at(s + "carpometacarpus");
      }
      if (cmc < 0) {
        miss(s + "carpometacarpus", forearm.empty() ? "the wing chain stops before it: no radius or ulna"
                                                    : fmt::format("no piece within {} mm of the radius and ulna", g));
        miss(s + "major_digit", "the wing chain stops before it: no carpometacarpus");
        miss(s + "alular_digit", "the wing chain stops before it: no carpometacarpus");
      } else {
        digits(side, cmc, forearm);
      }
    }
  }

  // Leg. Anchored on the tibiotarsus, the longest leg bone of a bird and the one a 1 mm scan keeps whole: the
  // femur's thin cortex around its marrow falls apart (sample phantom: 39 % of it in the mask, in pieces of 6-18 mm
  // of its 38), so a chain from the hip took a femur fragment and found nothing beyond it. The tibiotarsus is
  // the longest free piece on the side ventral and posterior of the sternum's centre (the legs hang below and behind
  // the breastbone; a folded wing can reach below it, but its forearm lies forward of the shoulder's fold) and at
  // least min_leg_bone_fraction of the body long; the femur the largest piece
  // within 2 g of the synsacrum, ventral of it and posterior of the sternum's centre (the hip is behind the
  // breastbone in every bird; the hip joint is a deep socket, a wider gap in CT); the tarsometatarsus the longest
  // piece within g of the tibiotarsus beyond it (farther from the hip by a quarter of its length, so a fragment
  // beside it is not taken; a speck of the tibiotarsus's end is nearer than the tarsometatarsus).
  void leg(int side) {
    const std::string s = side > 0 ? "l_" : "r_";
    const int sternum = at("sternum");
    const auto lateral = [&](int i) { return on_side(i, side); };
    const double g = o_.max_joint_gap_mm;
    const double hip_d = hip_ >= 0 ? d(hip_) : kInf;
    const double sternum_a = sternum >= 0 ? a(sternum) : kInf;
    const double sternum_d = sternum >= 0 ? d(sternum) : kInf;
    int femur = at(s + "femur");
    if (femur < 0 && hip_ >= 0) {
      femur = best([&](int i) { return lateral(i) && gap(i, hip_) <= 2 * g && d(i) < hip_d && a(i) < sternum_a; },
                   [&](int i) { return -vol(i); });
      if (femur >= 0)
        give(femur, s + "femur", "largest lateral piece within reach of the synsacrum, ventral of it");
      else
        miss(s + "femur",
             fmt::format("no piece within {} mm of the synsacrum (ventral of it, posterior of the sternum)", 2 * g));
    } else if (femur < 0) {
      miss(s + "femur", "no synsacrum (or thoracic spine) to find the hip");
    }
    int tibio = at(s + "tibiotarsus");
    if (tibio < 0) {
      tibio = best(
          [&](int i) {
            return lateral(i) && d(i) < sternum_d && a(i) < sternum_a &&
                   f(i).length_mm >= o_.min_leg_bone_fraction * L_;
          },
          [&](int i) { return -f(i).length_mm; });
      if (tibio >= 0)
        give(tibio, s + "tibiotarsus", "longest lateral piece ventral and posterior of the sternum's centre");
      else
        miss(s + "tibiotarsus", fmt::format("no lateral piece ventral of the sternum {:.0f} mm long or more",
                                            o_.min_leg_bone_fraction * L_));
    }
    tibio = at(s + "tibiotarsus");  // -1 when the piece found was refused (implausible_as)
    if (at(s + "tarsometatarsus") < 0) {
      if (tibio < 0) {
        miss(s + "tarsometatarsus", "the leg chain stops before it: no tibiotarsus");
      } else {
        // The tibiotarsus's thin distal shaft can break off (noise seeds 2 and 3: a 10 mm piece, touching it or a
        // few mm from it, between it and the tarsometatarsus): the search also goes on from the pieces within g of
        // it, the longest beyond is the tarsometatarsus, and the others touching the tibiotarsus are its fragments.
        std::vector<int> end = {tibio};
        for (int i = 0; i < static_cast<int>(p_.size()); ++i)
          if (free(i) && lateral(i) && gap(i, tibio) <= g) end.push_back(i);
        const double reach = hip_ >= 0 ? dist(tibio, hip_) + 0.25 * f(tibio).length_mm : -kInf;
        const int t =
            best([&](int i) { return lateral(i) && gap_to(i, end) <= g && (hip_ < 0 || dist(i, hip_) > reach); },
                 [&](int i) { return -f(i).length_mm; });
        if (t >= 0)
          give(t, s + "tarsometatarsus", "longest piece of the leg chain beyond the tibiotarsus");
        else
          miss(s + "tarsometatarsus",
               fmt::format("no piece within {} mm of the tibiotarsus and farther from the hip", g));
        for (std::size_t k = 1; k < end.size(); ++k)
          if (free(end[k]) && o_.touch_mm > 0.0 && gap(end[k], tibio) < o_.touch_mm) {
            out_.part_of[static_cast<std::size_t>(end[k])] = s + "tibiotarsus";
            out_.reasons[static_cast<std::size_t>(end[k])] = "fragment of " + s + "tibiotarsus (touches it)";
          }
      }
    }
    toes(side);
  }

  // The toes beyond the tarsometatarsus: the hallux the most posterior piece, the others medial to lateral; when
  // the pieces at the foot are not as many as the toes sought, none is named.
  void toes(int side) {
    const std::string s = side > 0 ? "l_" : "r_";
    const auto lateral = [&](int i) { return on_side(i, side); };
    const double g = o_.max_joint_gap_mm;
    const int prev = at(s + "tarsometatarsus");
    const std::string toe_names[] = {s + "toe_1", s + "toe_2", s + "toe_3", s + "toe_4"};
    if (prev < 0) {
      for (const auto& t : toe_names) miss(t, "the leg chain stops before it: no tarsometatarsus");
      return;
    }
    const double toe_reach = hip_ >= 0 ? dist(prev, hip_) : -kInf;
    std::vector<int> near =
        ranked([&](int i) { return lateral(i) && gap(i, prev) <= g && (hip_ < 0 || dist(i, hip_) > toe_reach); },
               [&](int i) { return gap(i, prev); });
    int wanted = 0;
    for (const auto& t : toe_names) wanted += !taken(t);
    if (wanted == 0) return;
    if (static_cast<int>(near.size()) != wanted) {
      for (int i : near)
        out_.reasons[static_cast<std::size_t>(i)] =
            fmt::format("toe piece, but {} pieces lie at the foot and {} toes are expected", near.size(), wanted);
      for (const auto& t : toe_names)
        miss(t, fmt::format("{} pieces at the foot, {} toes expected (toes merged or missing)", near.size(), wanted));
      return;
    }
    // Hallux: the one pointing back (most posterior centroid); the others medial to lateral.
    std::stable_sort(near.begin(), near.end(), [&](int x, int y) { return a(x) < a(y); });
    std::size_t k = 0;
    if (!taken(toe_names[0])) give(near[k++], toe_names[0], "most posterior toe piece (hallux)");
    std::vector<int> rest(near.begin() + static_cast<std::ptrdiff_t>(k), near.end());
    std::stable_sort(rest.begin(), rest.end(), [&](int x, int y) { return std::abs(l(x)) < std::abs(l(y)); });
    std::size_t r = 0;
    for (int t = 1; t < 4; ++t)
      if (!taken(toe_names[t])) give(rest[r++], toe_names[t], "forward toe, medial to lateral");
  }

  // Fragments of the humerus: unnamed pieces touching it (split from its connected piece, no joint gap between), too
  // short to be a radius or an ulna, whose centroids lie on its long axis within its half-width (the mean cross-
  // section's radius) join it. A bend cut at a tucked elbow or a constriction above the condyles leaves the condyles
  // in a piece of their own, which lies on the humerus's axis; a forearm bone's end lies on its own axis, beside it.
  // Otherwise the condyles are the nearest piece at the elbow and take the radius's or the ulna's name (over the
  // phantom family, 8 of 14 such names).
  void humerus_fragments(int side, int humerus) {
    const std::string s = side > 0 ? "l_" : "r_";
    if (o_.touch_mm <= 0.0) return;
    const double half_width = std::sqrt(vol(humerus) / std::max(f(humerus).length_mm, 1e-9) / std::numbers::pi);
    for (int i = 0; i < static_cast<int>(p_.size()); ++i) {
      if (!free(i) || !on_side(i, side) || gap(i, humerus) >= o_.touch_mm || vol(i) >= vol(humerus)) continue;
      if (!fragment_for(i, s + "radius") || !fragment_for(i, s + "ulna")) continue;
      if (axis_distance(i, humerus) > half_width) continue;
      out_.part_of[static_cast<std::size_t>(i)] = s + "humerus";
      out_.reasons[static_cast<std::size_t>(i)] = "fragment of " + s + "humerus (touches it, on its axis)";
    }
  }

  // The radius and ulna with their fragments: unnamed pieces touching either (split from their connected piece, no
  // joint gap between: the thin shafts narrow and their distal ends merge at the wrist) join the bone they touch
  // (the nearer of the two; a tie goes to the bone whose long axis passes closer), so that the hand is looked for
  // beyond them.
  std::vector<int> forearm_with_fragments(int side) {
    const std::string s = side > 0 ? "l_" : "r_";
    std::map<std::string, std::vector<int>> parts;
    for (const char* b : kForearmBones)
      if (at(s + b) >= 0) parts[s + b].push_back(at(s + b));
    std::vector<int> forearm;
    for (const auto& [name, set] : parts) forearm.insert(forearm.end(), set.begin(), set.end());
    if (o_.touch_mm <= 0.0 || forearm.empty()) return forearm;
    for (bool grew = true; grew;) {
      grew = false;
      for (int i = 0; i < static_cast<int>(p_.size()); ++i) {
        if (!free(i) || !on_side(i, side) || gap_to(i, forearm) >= o_.touch_mm || f(i).cut_at_bend ||
            hand_off_forearm(i, side))
          continue;
        // A fragment is smaller than the bone it would join: a piece larger than both is a bone of its own.
        if (std::all_of(parts.begin(), parts.end(), [&](const auto& kv) { return vol(i) > vol(at(kv.first)); }))
          continue;
        std::string to;
        double best_gap = kInf, best_line = kInf;
        for (const auto& [name, set] : parts) {
          const double gp = gap_to(i, set), ln = axis_distance(i, at(name));
          if (gp < best_gap - 1e-6 || (gp < best_gap + 1e-6 && ln < best_line))
            to = name, best_gap = gp, best_line = ln;
        }
        out_.part_of[static_cast<std::size_t>(i)] = to;
        out_.reasons[static_cast<std::size_t>(i)] = "fragment of " + to + " (touches it beyond the elbow)";
        parts[to].push_back(i), forearm.push_back(i), grew = true;
      }
    }
    return forearm;
  }

  // Piece i, touching the forearm, is the hand rather than a fragment of it: it is no fragment for a carpometacarpus
  // (at least half its proportion long), smaller than the forearm's longest bone, and its axis turns more than
  // kWristTurnDeg off that bone's. At a joint space below the voxel size the hand touches the forearm's end, and the
  // separation parts them where the axis turns. A forearm bone's own fragments continue its shaft, and the radius runs
  // beside the ulna: over the phantom family both lie within 7 deg of the bone they touch; hands at the wrist turn
  // 36-61 deg. The longest bone, not the nearest: a stub of the ulna at the elbow has no axis to measure against.
  // Smaller, as a hand is than its forearm: a leg bone beyond a femur the chain took for the ulna (a phantom family
  // variant, true bone mask) is larger.
  bool hand_off_forearm(int i, int side) const {
    const std::string s = side > 0 ? "l_" : "r_";
    const int axis = longest_forearm_bone(side);
    return axis >= 0 && !fragment_for(i, s + "carpometacarpus") && vol(i) < vol(axis) &&
           axis_angle_deg(i, axis) > kWristTurnDeg;
  }
  // The named radius, ulna or radioulna that is longest (-1: none): the forearm's axis.
  int longest_forearm_bone(int side) const {
    const std::string s = side > 0 ? "l_" : "r_";
    int longest = -1;
    for (const char* b : kForearmBones)
      if (const int j = at(s + b); j >= 0 && (longest < 0 || f(j).length_mm > f(longest).length_mm)) longest = j;
    return longest;
  }
  // Piece i's centroid lies past an end of piece j, along j's axis.
  bool beyond(int i, int j) const {
    return std::abs(glm::dot(f(i).body - f(j).body, f(j).axis_body)) > 0.5 * f(j).length_mm;
  }
  // The angle (deg, 0-90) between the axes of pieces i and j.
  double axis_angle_deg(int i, int j) const {
    return std::acos(std::min(1.0, std::abs(glm::dot(f(i).axis_body, f(j).axis_body)))) * 180.0 / std::numbers::pi;
  }

  // The hand from the piece nearest the wrist: the major and minor metacarpals run side by side, fused only at
  // their ends, and at 1 mm voxels they fall into two pieces; the nearer can be the thin minor one (noise seeds 2
  // and 3 of the sample phantom: 24-25 of the hand's 201 voxels). Free pieces beside `first` (within the middle
  // half of its length, axis within 15 deg of its, within max_joint_gap_mm) join it; the largest is named
  // `name`, the others are left out of it (the minor metacarpal would tilt and shift the hand's axis: on seed 1
  // merging it moved the wrists 0.4-0.9 voxel). Forearm fragments at the hand lie at its ends, 28-30 deg off its
  // axis; digits beyond them. Returns the named piece.
  int metacarpals(int first, const std::function<bool(int)>& lateral, const std::string& name) {
    std::vector<int> group = {first};
    const double len = std::max(f(first).length_mm, 1e-9);
    for (int i = 0; i < static_cast<int>(p_.size()); ++i)
      if (i != first && free(i) && lateral(i) && gap(i, first) <= o_.max_joint_gap_mm &&
          std::abs(glm::dot(f(i).body - f(first).body, f(first).axis_body)) <= 0.25 * len &&
          axis_angle_deg(i, first) <= 15.0)
        group.push_back(i);
    const int main = *std::max_element(group.begin(), group.end(), [&](int x, int y) { return vol(x) < vol(y); });
    give(main, name,
         group.size() == 1 ? "piece nearest to the wrist (radius, ulna)"
                           : "largest of the metacarpal pieces side by side nearest to the wrist (radius, ulna)");
    for (int i : group)
      if (i != main) out_.reasons[static_cast<std::size_t>(i)] = "metacarpal piece beside " + name + ", left out of it";
    return main;
  }

  // Distance (mm) from piece i's centroid to piece j's long axis (the line through j's centroid).
  double axis_distance(int i, int j) const {
    const glm::dvec3 q = f(i).body - f(j).body;
    return glm::length(q - glm::dot(q, f(j).axis_body) * f(j).axis_body);
  }

  // The digits at the hand: the major digit continues the carpometacarpus beyond its distal end (the end away
  // from the wrist), the alular digit sits at its wrist end. A piece is placed by where its centroid falls
  // along the hand's axis, t from -1/2 (wrist end) to +1/2 (distal end) of the hand's length: the major digit
  // beyond 1/4, the alular digit before -1/4 with its axis within 25 deg of the hand's (it lies along the hand's
  // leading edge; a fragment of the forearm's distal end there is a blob at random orientation: 28 deg on the
  // sample phantom, the alula 6-20 deg — a margin measured on the phantoms, not a law). Fragments of the
  // hand's minor metacarpal lie between, and are no digit.
  void digits(int side, int cmc, const std::vector<int>& forearm) {
    const std::string s = side > 0 ? "l_" : "r_";
    const double g = o_.max_joint_gap_mm;
    // The wrist end: of the hand's two ends (centroid +- half its length along its axis), the one nearer to an
    // end of a forearm piece. Not the end nearer the forearm's centre, which a folded hand points back toward.
    glm::dvec3 axis = f(cmc).axis_body;
    double near_plus = kInf, near_minus = kInf;
    for (int i : forearm)
      for (double e : {-0.5, 0.5}) {
        const glm::dvec3 q = f(i).body + e * f(i).length_mm * f(i).axis_body;
        near_plus = std::min(near_plus, glm::length(f(cmc).body + 0.5 * f(cmc).length_mm * axis - q));
        near_minus = std::min(near_minus, glm::length(f(cmc).body - 0.5 * f(cmc).length_mm * axis - q));
      }
    if (near_plus < near_minus) axis = -axis;  // +axis: away from the wrist
    const double len = std::max(f(cmc).length_mm, 1e-9);
    const auto t = [&](int i) { return glm::dot(f(i).body - f(cmc).body, axis) / len; };
    const auto near = [&](int i) { return on_side(i, side) && gap(i, cmc) <= g; };
    if (!taken(s + "major_digit")) {
      const int m = best([&](int i) { return near(i) && t(i) > 0.25; }, [&](int i) { return gap(i, cmc); });
      if (m >= 0)
        give(m, s + "major_digit", "piece beyond the distal end of the hand (carpometacarpus)");
      else
        miss(s + "major_digit", fmt::format("no piece within {} mm of the hand's distal end", g));
    }
    if (!taken(s + "alular_digit")) {
      const int m = best([&](int i) { return near(i) && t(i) < -0.25 && axis_angle_deg(i, cmc) <= 25.0; },
                         [&](int i) { return gap(i, cmc); });
      if (m >= 0)
        give(m, s + "alular_digit", "piece at the wrist end of the hand (carpometacarpus), along it");
      else
        miss(s + "alular_digit",
             fmt::format("no piece within {} mm of the hand's wrist end lying along the hand (below "
                         "the resolution, or merged)",
                         g));
    }
  }

  // The radius and the ulna: the (up to two) nearest pieces beyond the humerus's distal end. One piece alone is both
  // bones not told apart, named the radioulna (a forearm in one piece: at the scan's resolution the two shafts touch,
  // or they lie too close to part). Two are told apart by where they lie (radius_side_of), else by thickness.
  // A forearm piece lies farther from the girdle's centre (`girdle`) than the humerus's centre, and has an end nearer
  // the humerus's elbow end than the shoulder end: the coracoid, scapula and their fragments touch the humerus at its
  // head.
  void forearm(int side, int humerus, const glm::dvec3& girdle) {
    const std::string s = side > 0 ? "l_" : "r_";
    const std::string radius = s + "radius", ulna = s + "ulna";
    const char* where = "the elbow (humerus)";
    const double g = o_.max_joint_gap_mm;
    if (taken(radius) && taken(ulna)) return;
    const auto miss_both = [&](const std::string& why) { miss(radius, why), miss(ulna, why); };
    const auto [shoulder, elbow] = humerus_ends(humerus, girdle);
    const double humerus_reach = glm::length(f(humerus).body - girdle);
    const auto nearest_end = [&](int i, const glm::dvec3& q) {
      const auto [e1, e2] = ends(i);
      return std::min(glm::length(e1 - q), glm::length(e2 - q));
    };
    std::vector<int> near = ranked(
        [&](int i) {
          return on_side(i, side) && gap(i, humerus) <= g && glm::length(f(i).body - girdle) > humerus_reach &&
                 nearest_end(i, elbow) < nearest_end(i, shoulder);
        },
        [&](int i) { return gap(i, humerus); });
    const int want = !taken(radius) + !taken(ulna);
    if (near.size() > static_cast<std::size_t>(want)) near.resize(static_cast<std::size_t>(want));
    if (near.empty()) {
      miss_both(fmt::format("no piece within {} mm of {}", g, where));
      return;
    }
    if (want == 1) {
      give(near[0], taken(radius) ? ulna : radius, std::string("remaining piece nearest to ") + where);
      return;
    }
    if (near.size() == 1) {
      // Both bones in one piece (or one of them lost): named as the forearm, so that the elbow and the wrist have
      // their adjacent bone, and never as the radius or the ulna alone.
      miss_both(fmt::format("one piece at {}, radius and ulna not told apart ({})", where, s + "radioulna"));
      give(near[0], s + "radioulna", fmt::format("one piece at {}: radius and ulna not told apart", where));
      return;
    }
    // Two fragments (each shorter than half of either bone's proportion of the body): which is which cannot be told
    // from their thickness, and they need not be these bones at all (over the phantom family, 16 of 22 such names
    // were wrong: pieces of the humerus, coracoid or hand).
    if (fragment_for(near[0], radius) && fragment_for(near[1], radius) && fragment_for(near[0], ulna) &&
        fragment_for(near[1], ulna)) {
      for (int i : near)
        out_.reasons[static_cast<std::size_t>(i)] =
            fmt::format("one of two fragments at {}: radius and ulna not told apart", where);
      miss_both(fmt::format("two fragments at {}, radius and ulna not told apart", where));
      return;
    }
    if (const int r = radius_side_of(shoulder, elbow, near[0], near[1]); r != 0) {
      const int ri = r > 0 ? near[0] : near[1];
      give(ri, radius, std::string("piece on the shoulder's side of the forearm (its leading edge) at ") + where);
      give(ri == near[0] ? near[1] : near[0], ulna, std::string("piece on the forearm's trailing edge at ") + where);
      return;
    }
    // Thicker rather than larger: a mean cross-section (volume over length) is the same for a bone and its
    // fragments, while a fragment of the ulna can hold less volume than the whole radius.
    const bool first_larger = section(near[0]) >= section(near[1]);
    give(first_larger ? near[1] : near[0], radius, std::string("thinner of two pieces at ") + where);
    give(first_larger ? near[0] : near[1], ulna, std::string("thicker of two pieces at ") + where);
  }

  // The ends of piece i's main axis, mm (body coordinates).
  std::pair<glm::dvec3, glm::dvec3> ends(int i) const {
    const glm::dvec3 half = 0.5 * f(i).length_mm * f(i).axis_body;
    return {f(i).body + half, f(i).body - half};
  }
  // The humerus's shoulder end (the one nearer the girdle's centre) and elbow end.
  std::pair<glm::dvec3, glm::dvec3> humerus_ends(int humerus, const glm::dvec3& girdle) const {
    const auto [e1, e2] = ends(humerus);
    return glm::length(e1 - girdle) < glm::length(e2 - girdle) ? std::pair{e1, e2} : std::pair{e2, e1};
  }

  // Mean cross-section of piece i (volume over length), mm2.
  double section(int i) const { return vol(i) / std::max(f(i).length_mm, 1e-9); }

  // Which of the forearm pieces a and b is the radius, from where they lie: +1 a, -1 b, 0 not told. The radius runs
  // along the forearm's leading edge, which faces the shoulder across the propatagium whenever the elbow is bent:
  // in the plane of shoulder, elbow and forearm, the radius lies on the shoulder's side of the forearm and the ulna
  // on the far side (the radius cranial, the ulna caudal: docs/references.md, "Forearm"). Untold when
  // the shoulder lies within 10 degrees of the forearm's line (the elbow straight or folded flat) or when the two
  // pieces lie less than half their mean radius apart across the forearm (side by side, not one in front of the other).
  int radius_side_of(const glm::dvec3& shoulder, const glm::dvec3& elbow, int a, int b) const {
    const glm::dvec3 along = 0.5 * (f(a).body + f(b).body) - elbow;
    if (glm::length(along) < 1e-9) return 0;
    const glm::dvec3 dir = glm::normalize(along), to_shoulder = shoulder - elbow;
    const glm::dvec3 across = to_shoulder - glm::dot(to_shoulder, dir) * dir;
    if (glm::length(across) < std::sin(10.0 * std::numbers::pi / 180.0) * glm::length(to_shoulder)) return 0;
    const double offset = glm::dot(f(a).body - f(b).body, glm::normalize(across));
    const double mean_radius =
        0.5 * (std::sqrt(section(a) / std::numbers::pi) + std::sqrt(section(b) / std::numbers::pi));
    if (std::abs(offset) < 0.5 * mean_radius) return 0;
    return offset > 0 ? 1 : -1;
  }

  const std::vector<PieceFeatures>& p_;
  const std::vector<std::vector<double>>& gap_;
  double L_;
  BoneNamingOptions o_;
  BoneNaming out_;
  std::map<std::string, int> where_;
  double total_mm3_ = 0;
  int column_ = -1;
  int hip_ = -1;
};

}  // namespace

BoneNaming name_bone_pieces(const std::vector<PieceFeatures>& pieces, const std::vector<std::vector<double>>& gap_mm,
                            double body_length_mm, const BoneNamingOptions& options) {
  return Namer(pieces, gap_mm, body_length_mm, options).run();
}

}  // namespace ivorybill::rig
