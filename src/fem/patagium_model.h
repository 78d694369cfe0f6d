// The patagium's FEM model: its tetrahedral mesh with node sets (the attachments to the humerus, the forearm
// and the hand; the leading edge), element sets (the skin; along the leading edge the propatagial ligament's
// collagen ends and elastic middle, the pars elastica), neo-Hookean materials, and the load that moves each
// attachment with its bone from one pose of the wing to another.
//
// Bones are their axes between the rig's joint centres (humerus shoulder-elbow, forearm elbow-wrist, hand
// wrist-digit). The membrane, as the CT shows it, ends where the arm's flesh thickens, some millimetres from the
// bones; the flesh between is taken as carried rigidly with its bone: a node is attached to the nearest bone
// axis when it lies within `attachment_band_mm` of the membrane's closest approach to that axis, except where
// two bones' attachments meet: nodes of tetrahedra reaching both are left free (two layers of them), since a
// tetrahedron moved by two rigid motions at once is crushed as the joint between them turns. The hand holds
// only membrane past the wrist (its turn, the wing's largest between tucked and spread, would drag the wrist's
// corner through the forearm's part). The ligament's ends insert on the bones: the leading edge's first
// `ligament_insertion_mm` move with the humerus, its last with the forearm.
// Each bone's motion is the rigid transform of a frame built from the joint centres (origin at the proximal
// joint, x along the bone, z normal to the plane of the bone and its neighbour) in each pose; the spin about
// the bone's own axis is the plane's. Large motions are split into load steps of at most `max_step_deg` (of any
// bone's rotation and of any joint's), each step's targets on the chain's arcs: the humerus's rotation
// interpolated and its shoulder moved linearly, each further bone's rotation relative to the one before
// interpolated and its proximal joint carried by it, so that the wing stays jointed at every step and no step
// asks a chord of a large rotation (CalculiX and the built-in solver ramp a step's displacements linearly).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "fem/fem_model.h"

namespace ivorybill::fem {

struct WingJointCentres {
  glm::dvec3 shoulder{0.0}, elbow{0.0}, wrist{0.0}, digit{0.0};  // mm LPS; digit: the hand's distal end
};

struct PatagiumMaterials {
  // Stand-ins, all estimates: bat wing skin's toe region is "hundreds of kilopascals" (Skulborstad, Swartz &
  // Goulbourne 2015, Bioinspir. Biomim. 10:036004), so mu 0.2 MPa; the pars elastica E ~ 1 MPa (mu 0.33 MPa);
  // the collagen ends far stiffer, held to 500 x the skin so the tangent stays well conditioned (collagen
  // itself is near 1 GPa). Every material nearly incompressible, K = 50 mu (initial Poisson's ratio 0.49).
  NeoHookean skin{"SKIN", 0.1, 2.0 / 10.0, "[E] bat wing skin toe region, mu 0.2 MPa"};
  NeoHookean ligament_elastic{"LIG_ELASTIC", 1.0 / 6.0, 2.0 / (50.0 / 3.0), "[E] pars elastica, E ~ 1 MPa"};
  NeoHookean ligament_collagen{"LIG_COLLAGEN", 50.0, 2.0 / 5000.0, "[E] collagen ends, held to 500 x skin"};
};

struct PatagiumModelOptions {
  double attachment_band_mm = 1.5;      // nodes within this of the membrane's closest approach to a bone axis
  double max_attachment_gap_mm = 20.0;  // a bone axis farther than this from the membrane is not attached
  double leading_edge_band_mm = 1.0;   // free boundary nodes over the shoulder-wrist segment this close to the foremost
  double ligament_width_mm = 2.0;      // the ligament's band behind the leading edge
  double ligament_insertion_mm = 3.0;  // the leading edge's length at each end that moves with its bone
  double collagen_end_fraction = 0.2;  // of the leading edge's length, at each end
  double max_step_deg = 15.0;
  PatagiumMaterials materials;
  std::string validate() const;
};

struct PatagiumModel {
  FemModel model;                 // node sets HUMERUS, FOREARM, HAND (those attached), LEADING_EDGE; element sets SKIN,
                                  // LIG_COLLAGEN, LIG_ELASTIC; steps "pose_1".."pose_k"
  double max_rotation_deg = 0.0;  // the largest bone rotation between the poses
  std::vector<std::string> attached;  // the bones with an attachment
  // The leading edge's two end nodes (nearest the shoulder and the wrist): the chord the QA follows.
  std::int32_t chord_start = -1, chord_end = -1;
  nlohmann::json to_json() const;
};

// mesh: the membrane's tetrahedra (positive; its element sets are replaced). rest: the joint centres of the
// mesh's pose; moved: of the pose to reach. InvalidInputError when no bone axis comes within
// max_attachment_gap_mm of the membrane, when fewer than two bones attach (a membrane held by one bone moves
// rigidly: nothing to solve), or when joint centres coincide; ConfigError for bad options.
PatagiumModel patagium_model(const FemModel& mesh, const WingJointCentres& rest, const WingJointCentres& moved,
                             const PatagiumModelOptions& options = {});

}  // namespace ivorybill::fem
