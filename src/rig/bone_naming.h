// Naming the pieces of a separated skeleton from their position, size and the gaps between them — the
// anatomy half of bone separation (bone_separation.h), kept apart so that it can be tested on pieces
// described by numbers alone.
//
// Coordinates are body coordinates (anterior, left, dorsal) in mm relative to a point on the midsagittal
// plane. The rules follow a bird's skeleton (thesis 2.3; the phantom, src/phantom/specimen.cpp):
//  - midline pieces (centroid within midline_fraction x body length of the plane): the skull is the most
//    anterior sizeable one (or the largest piece touching it: a skull in parts), the pygostyle the most posterior;
//    the sternum the most ventral of the large ones; the furcula the one anterior of the sternum, ventral of the
//    vertebral column and nearer to the sternum than to the skull; of the two largest dorsal ones the posterior is the
//    synsacrum and the anterior the thoracic spine; the pieces between the thoracic spine and the skull are the
//    cervical vertebrae, named 1 (posterior) to N only when there are exactly N of them.
//  - each side: the coracoid is the piece anterior of the sternum's centre and ventral of the column, its axis
//    mostly dorso-ventral, at most 0.26 of the body long, closest to the sternum (a piece a tenth of the body long
//    before a shorter one); the scapula the piece along the anterior axis closest to the column and dorsal of the
//    coracoid; the wing is a chain outward from the shoulder (coracoid and scapula) by the smallest gaps: humerus,
//    then the forearm (of two pieces the radius the one on the shoulder's side of the forearm while the elbow is bent,
//    else the thinner; one piece the radioulna, both bones not told apart), the carpometacarpus (a piece touching the
//    forearm when it turns off it at the wrist; not a piece beyond the forearm in line with it), the digits (the
//    major digit beyond the hand's distal end, the alular digit at its wrist end); the leg a chain from the synsacrum:
//    femur, tibiotarsus, tarsometatarsus, toes (the hallux the most posterior, then toes 2-4 from medial to lateral).
// A chain stops at the first link with no piece within max_joint_gap_mm; the bones beyond are reported
// missing with that reason rather than guessed from fragments. A limb bone is named only when its piece's length
// is 0.5 to 1.5 times the bone's proportion of the body in a woodpecker, a scapula only when it is a blade, and
// the cervical vertebrae only when their pieces are alike: a fragment or a merged piece keeps no name, and says why.
// A fragment at the elbow may be the radius or ulna beside a whole forearm bone, but two fragments there are not
// told apart; a piece touching the humerus on its axis, too short for either, is the humerus's (its condyles cut off).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::rig {

struct PieceFeatures {
  double volume_mm3 = 0.0;
  glm::dvec3 body{0.0};       // centroid (anterior, left, dorsal), mm
  glm::dvec3 axis_body{0.0};  // unit main axis in body coordinates (sign arbitrary)
  double length_mm = 0.0;     // extent along the main axis
  double breadth_mm = 0.0;    // extent along the second principal axis (0: unknown, no shape test)
  std::string fixed_name;     // already named (e.g. by a landmark): kept, and taken out of the rules
  // A part of a limb piece cut where its centreline turns (bend_split.h): it meets its neighbour across the cut at a
  // joint, so it is a bone of its own even where it touches that neighbour (a hand cut from the forearm at the wrist).
  bool cut_at_bend = false;
};

struct BoneNamingOptions {
  double midline_fraction = 0.05;
  double max_joint_gap_mm = 8.0;
  int cervical_count = 5;
  std::vector<std::string> reserved;  // names no rule may give (e.g. a landmark's bone absent from the mask)
  // Pieces closer than this (mm) touch: parts of one connected piece split apart, with no joint gap between.
  // A piece touching the radius or ulna is a fragment of it (BoneNaming::part_of), unless it is a whole
  // carpometacarpus long and turns off the forearm's axis at the wrist (more than 30 deg): that piece is the hand.
  // So a hand in line with the forearm, or an alula, that the mask fuses to the forearm's end is taken for
  // forearm, and the hand reported missing beyond it. A free midline piece touching the skull or the sternum
  // is a fragment of it (the braincase split from the bill, the keel from the plate). 0: off.
  double touch_mm = 0.0;
  // The tibiotarsus, which anchors the leg, is at least this fraction of the body long (sample phantom: 58 mm
  // of 198, the tarsometatarsus 30, the femur 38; a tenth leaves out fragments and toes).
  double min_leg_bone_fraction = 0.1;
};

struct BoneNaming {
  std::vector<std::string> names;  // per piece, "" when unnamed
  // Per piece: the named bone it is a fragment of ("" for none): a piece touching the radius or ulna beyond
  // the elbow (their distal ends, split off where the thin shafts narrow), or a midline piece touching the
  // skull or the sternum, belongs to that bone, so the separation merges it into its label.
  std::vector<std::string> part_of;
  std::vector<std::string> reasons;  // per piece: the rule, or why no rule applied
  std::vector<std::string> missing;  // "name: reason" for expected bones left without a piece
};

// gap_mm[a][b]: smallest distance between the two pieces' voxel centres (symmetric; +inf when farther
// than any chain link could be). body_length_mm > 0.
BoneNaming name_bone_pieces(const std::vector<PieceFeatures>& pieces, const std::vector<std::vector<double>>& gap_mm,
                            double body_length_mm, const BoneNamingOptions& options = {});

}  // namespace ivorybill::rig
