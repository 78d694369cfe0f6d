// Anatomy of the phantom. Numbers are mm in the body frame (x anterior, y left, z dorsal) of a
// full-size specimen; a whole side is written once for the left and mirrored (y -> -y) for the right.
//
// Sources of the proportions (docs/references.md, "Skeleton proportions"):
//  - humerus 66, radius 70, carpometacarpus 37 mm [E]: the Pileated Woodpecker's 54.5, 57.7, 30.5 mm
//    (Gatesy & Middleton 1997, J Vertebr Paleontol 17:308) scaled by (mass ratio)^(1/3); ulna 72 mm ("slightly longer
//    than the radius"), major digit 20 mm and alula 10 mm are estimates [E] from the pigeon/Pileated ratios of the same
//    table.
//  - 5 neck joints as the thesis rig; 12 rectrices; 21 remiges per wing indexed from the body outward
//    (thesis ch. 6); three forward toes and a nearly lateral hallux (thesis 2.3.4).
//  - egg-shaped humeral head (thesis 2.3.3).
// Everything else (trunk, head, leg lengths, radii, cortical thicknesses) is an estimate for a
// 450-570 g woodpecker [E], chosen so that the specimen fits the thesis scan field (267 mm) in both poses.
#include "phantom/specimen.h"

#include <cmath>
#include <functional>
#include <numbers>

#include "core/error.h"
#include "phantom/joint_space.h"

namespace ivorybill::phantom {

std::string to_string(Pose p) { return p == Pose::tucked ? "tucked" : "spread"; }

Pose parse_pose(const std::string& s) {
  if (s == "tucked") return Pose::tucked;
  if (s == "spread") return Pose::spread;
  throw ConfigError("unknown pose '" + s + "' (allowed: tucked, spread)");
}

namespace {

constexpr double deg = std::numbers::pi / 180.0;
using glm::dmat3;
using glm::dvec3;

dmat3 rot_z(double a) {
  dmat3 m(1.0);
  m[0] = dvec3(std::cos(a), std::sin(a), 0.0);
  m[1] = dvec3(-std::sin(a), std::cos(a), 0.0);
  return m;
}
dmat3 rot_y(double a) {
  dmat3 m(1.0);
  m[0] = dvec3(std::cos(a), 0.0, -std::sin(a));
  m[2] = dvec3(std::sin(a), 0.0, std::cos(a));
  return m;
}
dmat3 rot_x(double a) {
  dmat3 m(1.0);
  m[1] = dvec3(0.0, std::cos(a), std::sin(a));
  m[2] = dvec3(0.0, -std::sin(a), std::cos(a));
  return m;
}
// Orthonormal frame with x along x_dir and z as close as possible to z_hint (right-handed).
dmat3 frame_from_x(dvec3 x_dir, dvec3 z_hint) {
  const dvec3 x = glm::normalize(x_dir);
  const dvec3 z = glm::normalize(z_hint - glm::dot(z_hint, x) * x);
  return dmat3(x, glm::cross(z, x), z);
}

// A joint frame in the (unmirrored, left-side) body frame.
struct Frame {
  dvec3 p{0.0};
  dmat3 r{1.0};
  dvec3 at(const dvec3& local) const { return p + r * local; }
  Frame child(const dvec3& offset, const dmat3& rotation = dmat3(1.0)) const { return {at(offset), r * rotation}; }
};

// Cortical thicknesses, mm [E]: thin-walled pneumatized wing bones of a mid-size bird (0.5-0.8 mm).
constexpr double humerus_cortex = 0.6, radius_cortex = 0.5, ulna_cortex = 0.6, cmc_cortex = 0.5;
constexpr double femur_cortex = 0.7, tibiotarsus_cortex = 0.6, tarsometatarsus_cortex = 0.5;
constexpr double cranium_cortex = 0.9;

class Builder {
 public:
  explicit Builder(const SpecimenOptions& o) : o_(o), scale_(o.scale * o.variation.size_scale) {
    // anterior -> +z (S), left -> +x (L), dorsal -> +y (P)
    spec_.body_to_lps = dmat3(dvec3(0, 0, 1), dvec3(1, 0, 0), dvec3(0, 1, 0));
  }

  // Side: +1 left (as written), -1 right (mirrored y -> -y in the body frame).
  dvec3 to_lps(const dvec3& body, int side) const {
    const dvec3 m(body.x, side * body.y, body.z);
    return spec_.body_to_lps * (scale_ * (m + body_shift)) + o_.centre_lps;
  }
  double len(double mm) const { return scale_ * mm; }
  // Radius of a limb bone: the bundled specimen's, times the variation's thickness scale.
  double bone_r(double mm) const { return mm * o_.variation.bone_thickness_scale; }
  const Variation& variation() const { return o_.variation; }

  // A long bone's cortex and cavity under the variation's interior (the bundled specimen's when as_built).
  struct Interior {
    double cortex;
    bool pneumatic;
  };
  Interior long_bone_interior(double cortex, bool pneumatic) const {
    const double c = cortex * o_.variation.cortex_scale;
    switch (o_.variation.interior) {
      case BoneInterior::as_built:
        return {c, pneumatic};
      case BoneInterior::hollow:
        return {c, true};
      case BoneInterior::marrow:
        return {c, false};
      case BoneInterior::solid:
        return {0.0, false};
    }
    return {c, pneumatic};
  }
  int part_index(const std::string& name) const {
    for (std::size_t i = 0; i < spec_.parts.size(); ++i)
      if (spec_.parts[i].name == name) return static_cast<int>(i);
    throw Error("phantom: no part named " + name);
  }

  int joint(const std::string& name, int parent, const Frame& f, int side, bool articulation = true) {
    spec_.joints.push_back({name, parent, to_lps(f.p, side), articulation});
    return static_cast<int>(spec_.joints.size()) - 1;
  }

  int bone(const std::string& name, int proximal, int distal, double cortex, bool pneumatic, bool long_bone) {
    BoneTruth b;
    b.id = static_cast<int>(spec_.bones.size()) + 1;
    b.name = name;
    b.proximal_joint = proximal;
    b.distal_joint = distal;
    if (distal >= 0) b.length_mm = glm::length(spec_.joints[distal].centre - spec_.joints[proximal].centre);
    b.cortical_mm = cortex * scale_ * o_.shell_scale;
    b.pneumatic = pneumatic;
    b.long_bone = long_bone;
    spec_.bones.push_back(b);
    return b.id;
  }

  // Starts a part; primitives are added with prim().
  Part& part(const std::string& name, PartRole role, int bone_id = 0, double cortex = 0.0, bool pneumatic = false) {
    Part p;
    p.name = name;
    p.role = role;
    p.bone_id = bone_id;
    p.shell_mm = cortex * scale_ * o_.shell_scale;
    p.pneumatic = pneumatic;
    spec_.parts.push_back(std::move(p));
    return spec_.parts.back();
  }
  Part& last() { return spec_.parts.back(); }

  // Primitives given in the body frame (left side), placed in LPS.
  void sphere(const dvec3& c, double r, int side) { last().primitives.push_back(make_sphere(to_lps(c, side), len(r))); }
  void cone(const dvec3& a, const dvec3& b, double ra, double rb, int side) {
    last().primitives.push_back(make_round_cone(to_lps(a, side), to_lps(b, side), len(ra), len(rb)));
  }
  void box(const dvec3& c, const dmat3& axes, const dvec3& half, double round, int side) {
    dmat3 m = spec_.body_to_lps;
    dmat3 a = axes;
    for (int i = 0; i < 3; ++i) a[i].y *= side;
    last().primitives.push_back(make_round_box(to_lps(c, side), m * a, half * scale_, len(round)));
  }
  void triangle(const dvec3& a, const dvec3& b, const dvec3& c, double half_thickness, int side) {
    last().primitives.push_back(
        make_round_triangle(to_lps(a, side), to_lps(b, side), to_lps(c, side), len(half_thickness)));
  }

  Specimen spec_;
  const SpecimenOptions& o_;
  double scale_;
  // Shift of the body frame so that the union of the bounding boxes of both poses with feathers is
  // centred on centre_lps (measured once from this model; tests check the fit in every preset).
  dvec3 body_shift{3.5, 0.0, -12.5};
};

// A long bone along local +x of `f`, from gap_p to length - gap_d, as one part.
void shaft(Builder& b, const Frame& f, const dvec3& from, const dvec3& to, double ra, double rb, int side) {
  b.cone(f.at(from), f.at(to), ra, rb, side);
}

struct Wing {
  int shoulder, elbow, wrist;
  Frame fs, fe, fw, fd, fa;
};

// Joint rotations of the wing per pose. Elbow and wrist flex about the local z axis (normal of the
// wing plane); the y rotations of the tucked pose move the folded forearm and hand lateral of the bone
// they fold onto, as in a folded wing.
struct WingPose {
  dmat3 shoulder, elbow, wrist, digit;
};

WingPose wing_pose(Pose pose) {
  WingPose w;
  if (pose == Pose::tucked) {
    // Z-fold: humerus back along the body, forearm forward, hand back; elbow and wrist flexed to 30 and
    // 35 deg, each folded segment tilted 25 deg out of the plane of the one before so that the folded bones
    // lie beside each other rather than through each other (they still touch near the joints).
    w.shoulder = frame_from_x(dvec3(-1.0, 0.15, -0.12), dvec3(0.05, 1.0, 0.25));
    w.elbow = rot_z(-150.0 * deg) * rot_y(-25.0 * deg);
    w.wrist = rot_z(145.0 * deg) * rot_y(-25.0 * deg);
    w.digit = rot_z(8.0 * deg);
  } else {
    // Partly spread, elevated and swept back so that the specimen with feathers fits the 270 mm field
    // of the thesis spread scan: elbow opened to 105 deg, wrist to 110 deg.
    // Humerus swept 65 deg back from lateral in the horizontal plane, then the wing plane lifted 50 deg
    // about the body's long axis (a gliding-upstroke posture).
    const double sweep = 65.0 * deg, elevation = 50.0 * deg;
    const dmat3 lift(dvec3(1, 0, 0), dvec3(0, std::cos(elevation), std::sin(elevation)),
                     dvec3(0, -std::sin(elevation), std::cos(elevation)));
    w.shoulder = lift * frame_from_x(dvec3(-std::sin(sweep), std::cos(sweep), 0.0), dvec3(0, 0, 1));
    w.elbow = rot_z(-(180.0 - 105.0) * deg);
    w.wrist = rot_z((180.0 - 110.0) * deg);
    w.digit = rot_z(-5.0 * deg);
  }
  return w;
}

// The pose's rotations with a variation's extra angles. Flexing the tucked fold further than a few degrees would
// push the folded bones through each other, so closing the fold is damped there.
WingPose varied_wing_pose(Pose pose, const WingVariation& v) {
  WingPose w = wing_pose(pose);
  w.shoulder =
      w.shoulder * rot_x(v.shoulder_deg.x * deg) * rot_y(v.shoulder_deg.y * deg) * rot_z(v.shoulder_deg.z * deg);
  const double closing = pose == Pose::tucked ? 0.4 : 1.0;
  const double elbow = v.elbow_deg < 0.0 ? closing * v.elbow_deg : v.elbow_deg;
  const double wrist = v.wrist_deg < 0.0 ? closing * v.wrist_deg : v.wrist_deg;
  w.elbow = rot_z(elbow * deg) * w.elbow;   // the elbow flexes toward -z rotation: + opens it
  w.wrist = rot_z(-wrist * deg) * w.wrist;  // the wrist toward +z: - opens it
  return w;
}

int build_wing(Builder& b, int root, Pose specimen_pose, int side, bool feathers, bool metal) {
  const std::string s = side > 0 ? "l_" : "r_";
  const Pose pose = b.variation().wing_pose(side, specimen_pose);
  const WingVariation& wv = b.variation().wing(side);
  const WingPose wp = varied_wing_pose(pose, wv);
  // Positions along a bone scale with its length: H along the humerus, F the forearm, D the hand.
  const auto H = [&](double x) { return x * wv.humerus_scale; };
  const auto F = [&](double x) { return x * wv.forearm_scale; };
  const auto D = [&](double x) { return x * wv.hand_scale; };
  const auto r = [&](double mm) { return b.bone_r(mm); };
  const Frame fs{dvec3(32.0, 21.0, 14.0), wp.shoulder};
  const Frame fe = fs.child(dvec3(H(66.0), 0.0, 0.0), wp.elbow);  // humerus 66 mm
  const Frame fw = fe.child(dvec3(F(70.0), 0.0, 0.0), wp.wrist);  // radius 70 mm (elbow -> wrist)
  const Frame fo = fe.child(dvec3(-1.8, 5.4, 0.0));               // olecranon: |wrist - olecranon| = 72 mm
  const Frame fd = fw.child(dvec3(D(37.0), 0.0, 0.0), wp.digit);  // carpometacarpus 37 mm
  const Frame ft = fd.child(dvec3(D(20.0), 0.0, 0.0));            // major digit 20 mm
  const Frame fa = fw.child(dvec3(D(5.0), -3.2, 0.0));            // alula on the leading edge
  const Frame fat = fa.child(dvec3(D(10.0), -1.2, 0.0));

  const int j_s = b.joint(s + "shoulder", root, fs, side);
  const int j_e = b.joint(s + "elbow", j_s, fe, side);
  const int j_o = b.joint(s + "olecranon", j_e, fo, side, false);
  const int j_w = b.joint(s + "wrist", j_e, fw, side);
  const int j_d = b.joint(s + "digit", j_w, fd, side);
  const int j_t = b.joint(s + "wingtip", j_d, ft, side, false);
  const int j_a = b.joint(s + "alula", j_w, fa, side);
  const int j_at = b.joint(s + "alula_tip", j_a, fat, side, false);

  // Humerus: egg-shaped head (thesis 2.3.3) centred on the shoulder joint, shaft, condyles as a capsule
  // along the elbow's hinge axis (local z) centred on the elbow joint. Pneumatized: the cavity is air.
  const auto [h_cortex, h_pneumatic] = b.long_bone_interior(humerus_cortex, true);
  const int humerus = b.bone(s + "humerus", j_s, j_e, h_cortex, h_pneumatic, true);
  b.part(s + "humerus", PartRole::bone, humerus, h_cortex, h_pneumatic);
  b.cone(fs.at(dvec3(0.0, 0.0, -1.4)), fs.at(dvec3(0.0, 0.0, 1.8)), r(4.2), r(3.0), side);
  shaft(b, fs, dvec3(3.5, 0, 0), dvec3(H(66.0) - 6.0, 0, 0), r(3.4), r(2.7), side);
  b.cone(fs.at(dvec3(H(66.0), 0.0, -2.3)), fs.at(dvec3(H(66.0), 0.0, 2.3)), r(2.6), r(2.6), side);

  const auto [r_cortex, r_pneumatic] = b.long_bone_interior(radius_cortex, false);
  const int radius = b.bone(s + "radius", j_e, j_w, r_cortex, r_pneumatic, true);
  b.part(s + "radius", PartRole::bone, radius, r_cortex, r_pneumatic);
  shaft(b, fe, dvec3(4.2, -2.6, 0), dvec3(F(70.0) - 2.8, -2.1, 0), r(1.9), r(1.5), side);

  const auto [u_cortex, u_pneumatic] = b.long_bone_interior(ulna_cortex, false);
  const int ulna = b.bone(s + "ulna", j_o, j_w, u_cortex, u_pneumatic, true);
  b.part(s + "ulna", PartRole::bone, ulna, u_cortex, u_pneumatic);
  shaft(b, fe, dvec3(-1.8, 5.4, 0), dvec3(F(70.0) - 2.4, 2.0, 0), r(2.3), r(1.8), side);
  if (b.variation().fused_forearm) {
    // Radius and ulna joined by bony bridges along the shaft: one piece at any resolution, as when they touch
    // or have fused. The bridges belong to the ulna (solid).
    b.part(s + "forearm_bridges", PartRole::bone, ulna);
    for (double t : {0.25, 0.5, 0.75}) {
      const double x = 4.2 + t * (F(70.0) - 7.0);
      b.cone(fe.at(dvec3(x, -2.6 + 0.5 * t, 0)), fe.at(dvec3(x, 5.4 - 3.4 * t, 0)), r(1.1), r(1.1), side);
    }
  }

  const auto [c_cortex, c_pneumatic] = b.long_bone_interior(cmc_cortex, false);
  const int cmc = b.bone(s + "carpometacarpus", j_w, j_d, c_cortex, c_pneumatic, true);
  b.part(s + "carpometacarpus", PartRole::bone, cmc, c_cortex, c_pneumatic);
  shaft(b, fw, dvec3(3.2, 0, 0), dvec3(D(37.0) - 1.7, 0, 0), r(2.0), r(1.4), side);
  b.part(s + "carpometacarpus_minor", PartRole::bone, cmc);  // minor metacarpal, solid
  shaft(b, fw, dvec3(D(9.0), 3.4, 0), dvec3(D(33.0), 2.0, 0), r(0.9), r(0.8), side);

  const int digit = b.bone(s + "major_digit", j_d, j_t, 0.0, false, false);
  b.part(s + "major_digit", PartRole::bone, digit);
  shaft(b, fd, dvec3(1.4, 0, 0), dvec3(D(20.0) - 1.0, 0, 0), r(1.3), r(0.6), side);

  const int alula = b.bone(s + "alular_digit", j_a, j_at, 0.0, false, false);
  b.part(s + "alular_digit", PartRole::bone, alula);
  b.cone(fa.at(dvec3(0.8, -0.1, 0)), fa.at(dvec3(D(9.4), -1.1, 0)), r(0.9), r(0.5), side);

  // Flesh of the wing.
  b.part(s + "upper_arm", PartRole::soft_tissue);
  b.cone(fs.at(dvec3(0, 0, 0)), fs.at(dvec3(H(62), 0, 0)), 8.5, 5.5, side);
  b.part(s + "forearm", PartRole::soft_tissue);
  b.cone(fe.at(dvec3(0, 1.5, 0)), fe.at(dvec3(F(68), 0, 0)), 6.5, 4.2, side);
  b.part(s + "hand", PartRole::soft_tissue);
  b.cone(fw.at(dvec3(0, 0.5, 0)), fw.at(dvec3(D(36), 1.0, 0)), 4.2, 3.0, side);
  b.part(s + "digit_flesh", PartRole::soft_tissue);
  b.cone(fd.at(dvec3(0, 0, 0)), fd.at(dvec3(D(20), 0, 0)), 2.8, 1.6, side);
  b.part(s + "alula_flesh", PartRole::soft_tissue);
  b.cone(fa.at(dvec3(0, 0, 0)), fa.at(dvec3(D(10), -1.2, 0)), 1.8, 1.0, side);

  // Patagium: a skin fold 1.2 mm thick [E] spanning shoulder, elbow and wrist, i.e. the triangle in
  // front of the elbow whose leading edge runs from the shoulder to the wrist (thesis 2.3.3, ch. 7).
  b.part(s + "patagium", PartRole::patagium);
  b.triangle(fs.p, fe.p, fw.p, 0.6, side);

  if (metal && side > 0) {
    // Lead pellet in the left forearm flesh between radius and ulna (the specimen's left wing holds
    // embedded lead, thesis ch. 4 [Q]); 3.2 mm across, about a No. 4 birdshot [E].
    const dvec3 c = fe.at(dvec3(30.0, 1.0, 3.0));
    b.part("lead_pellet", PartRole::metal);
    b.sphere(c, 1.6, side);
    b.spec_.pellet = {true, b.to_lps(c, side), b.len(1.6)};
  }

  if (!feathers) return j_s;
  // Remiges: 21 per wing indexed from the body outward (thesis ch. 6): 1-11 secondaries on the ulna,
  // 12-17 primaries on the carpometacarpus, 18-21 on the major digit. Lengths and widths [E] are
  // shortened against a real Ivory-bill so the specimen stays inside the scan field.
  for (int i = 1; i <= 21; ++i) {
    Frame bone_frame;
    dvec3 root_local;
    std::string bone_name;
    double length, width;
    if (i <= 11) {
      bone_frame = fe;
      const double u = 4.0 + (i - 1) * F(6.0);
      root_local = dvec3(u, 5.4 - 3.4 * (u + 1.8) / (F(70.0) - 0.6) + 1.2, 0.0);
      bone_name = s + "ulna";
      length = 52.0 + 0.5 * i;
      width = 15.0;
    } else if (i <= 17) {
      bone_frame = fw;
      root_local = dvec3(4.0 + (i - 12) * D(6.0), 2.4, 0.0);
      bone_name = s + "carpometacarpus";
      length = 60.0 + 2.0 * (i - 12);
      width = 13.0;
    } else {
      bone_frame = fd;
      root_local = dvec3(2.0 + (i - 18) * D(5.5), 1.0, 0.0);
      bone_name = s + "major_digit";
      length = 70.0 + 1.5 * (i - 18);
      width = 12.0;
    }
    root_local.z = (i - 11) * 0.35;  // shingle-like stacking so neighbouring vanes stay distinct sheets
    // Feather direction in the bone's wing plane, angle from the bone axis toward the trailing edge.
    // Spread: secondaries nearly perpendicular, primaries fanning toward the tip (in the spirit of the
    // index weighting of thesis eq. 6.4, power 1 for secondaries and 3 for primaries). Tucked: the
    // feathers fold back along the body (posterior projected into the wing plane).
    double gamma;
    if (pose == Pose::spread) {
      if (i <= 11) {
        gamma = (100.0 - 2.0 * (i - 1)) * deg;
      } else {
        const double t = (i - 12) / 9.0;
        gamma = (70.0 - 55.0 * (1.0 - std::pow(1.0 - t, 3.0))) * deg * 0.5 + (70.0 - 55.0 * t) * deg * 0.5;
      }
    } else {
      const dvec3 back(-1.0, 0.0, -0.08);
      const dvec3 lx = bone_frame.r[0], ly = bone_frame.r[1];
      gamma = std::atan2(glm::dot(back, ly), glm::dot(back, lx)) + (i - 11) * 0.4 * deg;
    }
    const Frame ff = bone_frame.child(root_local, rot_z(gamma));
    const std::string name = s + "remex_" + (i < 10 ? "0" : "") + std::to_string(i);
    b.part(name, PartRole::feather);
    b.cone(ff.at(dvec3(0, 0, 0)), ff.at(dvec3(length, 0, 0)), 0.7, 0.25, side);  // rachis
    const dvec3 p0 = ff.at(dvec3(0.15 * length, -0.3 * width, 0)), p1 = ff.at(dvec3(0.15 * length, 0.7 * width, 0));
    const dvec3 p2 = ff.at(dvec3(0.9 * length, 0.35 * width, 0)), p3 = ff.at(dvec3(length, 0.0, 0));
    b.triangle(p0, p1, p2, 0.15, side);  // vane 0.3 mm thick [E]
    b.triangle(p0, p2, p3, 0.15, side);
    b.spec_.feathers.push_back({name, "remex", i, bone_name, b.to_lps(ff.p, side),
                                b.to_lps(ff.at(dvec3(length, 0, 0)), side), b.len(length), b.len(width), b.len(0.3)});
  }
  (void)j_at;
  (void)j_t;
  return j_s;
}

void build_leg(Builder& b, int sacrum, int side) {
  const std::string s = side > 0 ? "l_" : "r_";
  const LegVariation& lv = b.variation().leg(side);
  const auto r = [&](double mm) { return b.bone_r(mm); };
  const Frame hip{dvec3(-32.0, 13.0, 0.0), dmat3(1.0)};
  // Flexion in the leg's sagittal plane (about the lateral axis), each joint carrying the segments beyond it.
  const dmat3 at_hip = rot_y(lv.hip_deg * deg), at_knee = at_hip * rot_y(lv.knee_deg * deg);
  const dmat3 at_ankle = at_knee * rot_y(lv.ankle_deg * deg);
  const dvec3 d_femur = at_hip * glm::normalize(dvec3(0.55, 0.15, -0.8));
  const dvec3 d_tibia = at_knee * glm::normalize(dvec3(-0.62, 0.05, -0.78));
  const dvec3 d_tmt = at_ankle * glm::normalize(dvec3(0.45, 0.0, -0.89));
  const dvec3 lateral(0.0, 1.0, 0.0);
  const dvec3 knee = hip.p + 38.0 * lv.femur_scale * d_femur;          // femur 38 mm [E]
  const dvec3 ankle = knee + 58.0 * lv.tibiotarsus_scale * d_tibia;    // tibiotarsus 58 mm [E]
  const dvec3 foot = ankle + 30.0 * lv.tarsometatarsus_scale * d_tmt;  // tarsometatarsus 30 mm [E]
  const int j_h = b.joint(s + "hip", sacrum, hip, side);
  const int j_k = b.joint(s + "knee", j_h, {knee, dmat3(1.0)}, side);
  const int j_a = b.joint(s + "ankle", j_k, {ankle, dmat3(1.0)}, side);
  const int j_f = b.joint(s + "foot", j_a, {foot, dmat3(1.0)}, side);

  const auto [f_cortex, f_pneumatic] = b.long_bone_interior(femur_cortex, false);
  const int femur = b.bone(s + "femur", j_h, j_k, f_cortex, f_pneumatic, true);
  b.part(s + "femur", PartRole::bone, femur, f_cortex, f_pneumatic);
  b.sphere(hip.p, r(3.0), side);
  b.cone(hip.p + 3.5 * d_femur, knee - 4.0 * d_femur, r(2.4), r(2.3), side);
  b.cone(knee - 2.2 * lateral, knee + 2.2 * lateral, r(2.5), r(2.5), side);

  const auto [t_cortex, t_pneumatic] = b.long_bone_interior(tibiotarsus_cortex, false);
  const int tibio = b.bone(s + "tibiotarsus", j_k, j_a, t_cortex, t_pneumatic, true);
  b.part(s + "tibiotarsus", PartRole::bone, tibio, t_cortex, t_pneumatic);
  b.cone(knee + 5.4 * d_tibia, ankle - 4.0 * d_tibia, r(2.6), r(1.9), side);
  b.cone(ankle - 2.0 * lateral, ankle + 2.0 * lateral, r(2.2), r(2.2), side);

  const auto [m_cortex, m_pneumatic] = b.long_bone_interior(tarsometatarsus_cortex, false);
  const int tmt = b.bone(s + "tarsometatarsus", j_a, j_f, m_cortex, m_pneumatic, true);
  b.part(s + "tarsometatarsus", PartRole::bone, tmt, m_cortex, m_pneumatic);
  b.cone(ankle + 4.8 * d_tmt, foot - 2.6 * d_tmt, r(2.2), r(2.0), side);

  b.part(s + "thigh", PartRole::soft_tissue);
  b.cone(hip.p, knee, 10.0, 6.5, side);
  b.part(s + "shank", PartRole::soft_tissue);
  b.cone(knee, ankle, 6.5, 3.6, side);
  b.part(s + "tarsus", PartRole::soft_tissue);
  b.cone(ankle, foot, 3.6, 3.0, side);

  // Toes: three long toes forward, the hallux nearly lateral (thesis 2.3.4). Lengths [E].
  const struct {
    const char* name;
    dvec3 dir;
    double length;
  } toes[] = {
      {"toe_1", dvec3(-0.2, 1.0, -0.05), 13.0},  // hallux
      {"toe_2", dvec3(1.0, -0.36, -0.1), 20.0},
      {"toe_3", dvec3(1.0, 0.0, -0.1), 24.0},
      {"toe_4", dvec3(1.0, 0.36, -0.1), 21.0},
  };
  for (const auto& t : toes) {
    const dvec3 d = glm::normalize(t.dir);
    const dvec3 tip = foot + t.length * d;
    const int j_t = b.joint(s + t.name + "_tip", j_f, {tip, dmat3(1.0)}, side, false);
    const int id = b.bone(s + t.name, j_f, j_t, 0.0, false, false);
    b.part(s + t.name, PartRole::bone, id);
    b.cone(foot + 2.8 * d, tip - 0.5 * d, 1.2, 0.7, side);
    b.part(s + t.name + "_flesh", PartRole::soft_tissue);
    b.cone(foot, tip, 2.2, 1.3, side);
  }
}

// A requested joint space of 0 is bones in contact: the articular surfaces overlap by this much, so the two bones
// are one piece at any resolution (a gap of exactly 0 would be a single touching point).
constexpr double contact_overlap_mm = 0.2;

// The joint spaces of one side, measured between the articular ends: at the shoulder the humeral head to the
// coracoid and the scapula, at the elbow the humeral condyles to the radius and the ulna, at the wrist the distal
// ends of radius and ulna to the proximal end of the carpometacarpus. (In the tucked pose the folded bones also
// touch beside the joints, as in a folded wing; that contact is not a joint space.) With a wanted space each is set
// by moving or sizing one articular end: the coracoid's and scapula's shoulder ends along their axes, the condyles'
// radius (to the nearer forearm bone) and then the radius's head along its axis, the carpometacarpus's proximal end
// along its axis. Every gap is measured and recorded, set or not.
class JointSpaces {
 public:
  JointSpaces(Builder& b, const std::string& side) : b_(b), s_(side) {}

  void set(double space_mm) {
    const double target = space_mm > 0.0 ? space_mm : -contact_overlap_mm;
    const double mm = b_.len(1.0);
    Primitive& condyle = prim("humerus", 2);
    const double r0 = condyle.ra;
    const double grow = solve_for_gap(
        [&](double d) {
          condyle.ra = condyle.rb = r0 + d;
          return std::min(elbow_gap("radius"), elbow_gap("ulna"));
        },
        target, -0.5 * r0, r0);
    condyle.ra = condyle.rb = r0 + grow;
    move_end_to_gap(
        prim("radius", 0), [&] { return elbow_gap("radius"); }, target, 3.0 * mm);
    // The wrist: the carpometacarpus's end first; where the fold leaves it beside rather than before the forearm
    // bones, the radius's distal end then reaches for it.
    const auto wrist = [&] { return wrist_gap("radius", "ulna"); };
    move_end_to_gap(prim("carpometacarpus", 0), wrist, target, 4.0 * mm);
    if (std::abs(wrist() - target) > 0.01) move_end_to_gap(prim("radius", 0), wrist, target, 3.0 * mm, End::b);
    move_end_to_gap(
        prim("coracoid", 0), [&] { return shoulder_gap("coracoid"); }, target, 8.0 * mm);
    move_end_to_gap(
        prim("scapula", 0), [&] { return shoulder_gap("scapula"); }, target, 8.0 * mm);
  }

  void record() {
    record_gap("shoulder", "humerus", "coracoid", shoulder_gap("coracoid"));
    record_gap("shoulder", "humerus", "scapula", shoulder_gap("scapula"));
    record_gap("elbow", "humerus", "radius", elbow_gap("radius"));
    record_gap("elbow", "humerus", "ulna", elbow_gap("ulna"));
    record_gap("wrist", "radius", "carpometacarpus", wrist_gap("radius"));
    record_gap("wrist", "ulna", "carpometacarpus", wrist_gap("ulna"));
  }

 private:
  Primitive& prim(const std::string& bone, int index) {
    return b_.spec_.parts[b_.part_index(s_ + bone)].primitives.at(static_cast<std::size_t>(index));
  }
  double shoulder_gap(const std::string& girdle_bone) {
    return gap_between({prim("humerus", 0)}, {prim(girdle_bone, 0)});
  }
  double elbow_gap(const std::string& forearm_bone) {
    return gap_between({prim("humerus", 2)}, {prim(forearm_bone, 0)});
  }
  // The carpometacarpus's proximal end to the distal ends of the named forearm bones.
  double wrist_gap(const std::string& bone, const std::string& other = "") {
    std::vector<Primitive> ends;
    for (const std::string& name : {bone, other})
      if (!name.empty()) ends.push_back(make_sphere(prim(name, 0).b, prim(name, 0).rb));
    const Primitive& cmc = prim("carpometacarpus", 0);
    return gap_between(ends, {make_sphere(cmc.a, cmc.ra)});
  }
  // Moves one end of the cone `q` along its axis (outward extends it) until `gap` is the target.
  enum class End { a, b };
  static void move_end_to_gap(Primitive& q, const std::function<double()>& gap, double target, double reach_mm,
                              End end = End::a) {
    glm::dvec3& moved = end == End::a ? q.a : q.b;
    const glm::dvec3 p0 = moved, out = glm::normalize(end == End::a ? q.a - q.b : q.b - q.a);
    const double t = solve_for_gap(
        [&](double d) {
          moved = p0 + d * out;
          return gap();
        },
        target, -reach_mm, reach_mm);
    moved = p0 + t * out;
  }
  void record_gap(const std::string& joint, const std::string& proximal, const std::string& distal, double gap_mm) {
    b_.spec_.joint_spaces.push_back({s_ + joint, s_ + proximal, s_ + distal, gap_mm});
  }

  Builder& b_;
  std::string s_;
};

}  // namespace

Specimen build_specimen(const SpecimenOptions& o) {
  if (!(o.scale > 0.0) || !(o.shell_scale > 0.0)) throw ConfigError("specimen scale and shell_scale must be > 0");
  if (const std::string why = o.variation.validate(); !why.empty()) throw ConfigError("phantom variation: " + why);
  Builder b(o);
  const int L = 1;
  const Frame origin{dvec3(0.0), dmat3(1.0)};
  const auto at = [](double x, double y, double z) { return Frame{dvec3(x, y, z), dmat3(1.0)}; };

  // Axial skeleton joints.
  const int root = b.joint("root", -1, origin, L);
  const int sacrum = b.joint("sacrum", root, at(-30, 0, 12), L);
  const int tail_base = b.joint("tail_base", sacrum, at(-60, 0, 14), L);
  const int tail_tip = b.joint("tail_tip", tail_base, at(-72, 0, 13), L, false);
  const dvec3 neck_pos[5] = {{40, 0, 18}, {46, 0, 28}, {49, 0, 39}, {54, 0, 48}, {61, 0, 54}};
  int neck[5];
  for (int i = 0; i < 5; ++i)
    neck[i] =
        b.joint("neck_" + std::to_string(i + 1), i == 0 ? root : neck[i - 1], at(neck_pos[i].x, 0, neck_pos[i].z), L);
  const dvec3 head_pos(69, 0, 57), bill_tip_pos(122, 0, 47);
  const int head = b.joint("head", neck[4], at(head_pos.x, 0, head_pos.z), L);
  const int bill_tip = b.joint("bill_tip", head, at(bill_tip_pos.x, 0, bill_tip_pos.z), L, false);
  const int furcula_apex = b.joint("furcula_apex", root, at(47, 0, -12), L, false);

  // Trunk soft tissue.
  b.part("trunk", PartRole::soft_tissue);
  b.cone(dvec3(-45, 0, 5), dvec3(18, 0, 3), 22.0, 30.0, L);
  b.part("breast", PartRole::soft_tissue);
  b.cone(dvec3(-25, 0, -12), dvec3(24, 0, -9), 19.0, 25.0, L);
  b.part("tail_flesh", PartRole::soft_tissue);
  b.cone(dvec3(-48, 0, 10), dvec3(-72, 0, 13), 13.0, 5.0, L);
  dvec3 prev(40, 0, 18);
  const double neck_r[6] = {13.0, 11.5, 10.5, 10.0, 9.5, 9.0};
  for (int i = 1; i < 6; ++i) {
    const dvec3 next = i < 5 ? neck_pos[i] : head_pos;
    b.part("neck_flesh_" + std::to_string(i), PartRole::soft_tissue);
    b.cone(prev, next, neck_r[i - 1], neck_r[i], L);
    prev = next;
  }
  const dvec3 cranium(81, 0, 61);
  b.part("head_flesh", PartRole::soft_tissue);
  b.sphere(cranium, 15.0, L);
  b.part("rhamphotheca", PartRole::soft_tissue);  // keratin bill sheath, skin-like density
  b.cone(dvec3(90, 0, 57), dvec3(123, 0, 46.5), 7.0, 1.0, L);

  // Axial bones (solid, except the braincase).
  const int spine = b.bone("thoracic_spine", sacrum, neck[0], 0.0, false, false);
  b.part("thoracic_spine", PartRole::bone, spine);
  b.cone(dvec3(-20, 0, 14), dvec3(38, 0, 19), 3.5, 3.0, L);
  const int synsacrum = b.bone("synsacrum", sacrum, tail_base, 0.0, false, false);
  b.part("synsacrum", PartRole::bone, synsacrum);
  // Plates are pitched a few degrees (as in a bird) so no flat face lies along a scan-grid plane, where a
  // voxel count would alias.
  b.box(dvec3(-36, 0, 14), rot_y(-6.0 * deg), dvec3(14, 9, 1.8), 1.2, L);
  const int sternum = b.bone("sternum", root, -1, 0.0, false, false);
  b.part("sternum", PartRole::bone, sternum);
  b.box(dvec3(-4, 0, -17), rot_y(9.0 * deg), dvec3(26, 16, 0.8), 0.5, L);  // plate
  // The keel is yawed 4 deg off the midsagittal plane (specimens are never exactly symmetric): a 2 mm
  // blade lying exactly in a grid plane would be counted as 0 or 2 voxels along its whole length.
  b.box(dvec3(-2, 0, -25), rot_y(9.0 * deg) * rot_z(4.0 * deg), dvec3(24, 0.6, 6), 0.4, L);  // keel
  const int furcula = b.bone("furcula", furcula_apex, -1, 0.0, false, false);
  b.part("furcula", PartRole::bone, furcula);
  b.sphere(dvec3(47, 0, -12), 1.8, L);
  b.cone(dvec3(36, 14, 11), dvec3(47, 0, -11), 1.4, 1.1, 1);
  b.cone(dvec3(36, 14, 11), dvec3(47, 0, -11), 1.4, 1.1, -1);
  const int pygostyle = b.bone("pygostyle", tail_base, tail_tip, 0.0, false, false);
  b.part("pygostyle", PartRole::bone, pygostyle);
  b.cone(dvec3(-61, 0, 14), dvec3(-71.5, 0, 13), 2.4, 1.4, L);
  for (int i = 0; i < 5; ++i) {
    const dvec3 a = neck_pos[i], c = i < 4 ? neck_pos[i + 1] : head_pos;
    const dvec3 d = glm::normalize(c - a);
    const int id = b.bone("cervical_" + std::to_string(i + 1), neck[i], i < 4 ? neck[i + 1] : head, 0.0, false, false);
    b.part("cervical_" + std::to_string(i + 1), PartRole::bone, id);
    b.cone(a + 1.2 * d, c - 1.2 * d, 2.6, 2.6, L);
  }
  const int skull = b.bone("skull", head, bill_tip, cranium_cortex, false, false);
  b.part("cranium", PartRole::bone, skull, cranium_cortex);  // braincase: shell around the brain
  b.sphere(cranium, 11.5, L);
  b.part("bill", PartRole::bone, skull);
  b.cone(dvec3(90, 0, 57), dvec3(121, 0, 47.3), 5.5, 0.6, L);

  for (int side : {1, -1}) {
    const std::string s = side > 0 ? "l_" : "r_";
    // Pectoral girdle: coracoid (shoulder to sternum) and scapula (along the back).
    const int j_cf = b.joint(s + "coracoid_foot", root, at(27, 9, -17), side, false);
    const int j_st = b.joint(s + "scapula_tip", root, at(-23, 12, 23), side, false);
    const int j_sh = build_wing(b, root, o.pose, side, o.feathers, o.metal);
    const int coracoid = b.bone(s + "coracoid", j_sh, j_cf, 0.0, false, false);
    b.part(s + "coracoid", PartRole::bone, coracoid);
    b.cone(dvec3(30, 15, 9), dvec3(27, 9, -16), 2.2, 2.8, side);
    const int scapula = b.bone(s + "scapula", j_sh, j_st, 0.0, false, false);
    b.part(s + "scapula", PartRole::bone, scapula);
    b.cone(dvec3(29, 15, 17), dvec3(-22, 12, 23), 1.8, 1.0, side);
    JointSpaces spaces(b, s);
    if (o.variation.joint_space_mm) spaces.set(*o.variation.joint_space_mm);
    spaces.record();
    build_leg(b, sacrum, side);
  }

  if (o.feathers) {
    // 12 rectrices [Q, thesis; docs/references.md], fanned +-27.5 deg and drawn 40 deg
    // ventral, 80 mm [E, shortened to fit the field]; index 1 is the bird's rightmost.
    for (int j = 1; j <= 12; ++j) {
      const double phi = (j - 6.5) * 5.0 * deg, tilt = 40.0 * deg, length = 80.0, width = 14.0;
      const dvec3 u(-std::cos(phi) * std::cos(tilt), std::sin(phi) * std::cos(tilt), -std::sin(tilt));
      const dvec3 w = glm::normalize(glm::cross(u, dvec3(0, 1, 0)));
      const dvec3 v = glm::cross(w, u);
      const dmat3 r(u, v, w);
      const Frame ff{dvec3(-62.0, (j - 6.5) * 1.6, 14.0 + (j - 6.5) * 0.0) + w * ((j % 2) * 0.4), r};
      const std::string name = std::string("rectrix_") + (j < 10 ? "0" : "") + std::to_string(j);
      b.part(name, PartRole::feather);
      b.cone(ff.at(dvec3(0, 0, 0)), ff.at(dvec3(length, 0, 0)), 0.8, 0.25, L);
      const dvec3 p0 = ff.at(dvec3(0.12 * length, -0.5 * width, 0)), p1 = ff.at(dvec3(0.12 * length, 0.5 * width, 0));
      const dvec3 p2 = ff.at(dvec3(0.95 * length, 0.35 * width, 0)), p3 = ff.at(dvec3(0.95 * length, -0.35 * width, 0));
      b.triangle(p0, p1, p2, 0.15, L);
      b.triangle(p0, p2, p3, 0.15, L);
      b.spec_.feathers.push_back({name, "rectrix", j, "pygostyle", b.to_lps(ff.p, L),
                                  b.to_lps(ff.at(dvec3(length, 0, 0)), L), b.len(length), b.len(width), b.len(0.3)});
    }
  }
  (void)bill_tip;
  (void)tail_tip;
  return std::move(b.spec_);
}

}  // namespace ivorybill::phantom
