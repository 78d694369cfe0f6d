// A finite-element model of a solid: nodes, linear tetrahedra, named element sets (regions) and node sets
// (attachments, edges), materials with their units, and load steps that prescribe node displacements. The value
// type the patagium's meshing builds and every exporter (CalculiX, Gmsh, FEBio, VTK) and the built-in solver
// read. Units: mm, N, MPa (so stresses in MPa = N/mm^2, forces in N).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::fem {

// Nodes 0..3 with det[x1-x0, x2-x0, x3-x0] > 0 (positive signed volume): the order CalculiX's C3D4, VTK's
// VTK_TETRA and Gmsh's type 4 expect.
using Tet4 = std::array<std::int32_t, 4>;

// CalculiX's NEO HOOKE: U = C10 (I1bar - 3) + (J - 1)^2 / D1, so the shear modulus mu = 2 C10 and the bulk
// modulus K = 2 / D1 (CalculiX User's Manual, "Hyperelastic materials").
struct NeoHookean {
  std::string name;  // as the material is called in the decks ("SKIN", "LIGAMENT_ELASTIC")
  double c10_mpa = 0.0;
  double d1_per_mpa = 0.0;
  std::string source;  // where the numbers come from ([Q] quoted, [E] estimate)
  double shear_modulus_mpa() const { return 2.0 * c10_mpa; }
  double bulk_modulus_mpa() const { return 2.0 / d1_per_mpa; }
};

struct ElementSet {
  std::string name;                    // "SKIN", "LIG_COLLAGEN", ...
  std::vector<std::int32_t> elements;  // indices into FemModel::tets
  std::string material;                // a NeoHookean's name
};

struct NodeSet {
  std::string name;  // "HUMERUS", "FOREARM", "LEADING_EDGE", ...
  std::vector<std::int32_t> nodes;
};

// One load step: each listed node set's nodes moved to prescribed displacements (mm) at the step's end, ramped
// linearly from the previous step's; nodes of no listed set are free.
struct LoadStep {
  std::string name;
  std::map<std::string, std::vector<glm::dvec3>> displacement_mm;  // node set name -> one displacement per node
};

struct FemModel {
  std::vector<glm::dvec3> nodes;  // mm
  std::vector<Tet4> tets;
  std::vector<ElementSet> element_sets;
  std::vector<NodeSet> node_sets;
  std::vector<NeoHookean> materials;
  std::vector<LoadStep> steps;
  // Which displacement components (x, y, z) the steps prescribe for a node set; a set not listed has all three
  // prescribed. A component not prescribed is free, e.g. {true, false, false} for a face held in x only, free
  // to contract sideways. Every exporter and the built-in solver read it.
  std::map<std::string, std::array<bool, 3>> prescribed_components;
  // The components a step prescribes for node set `name`.
  std::array<bool, 3> components_of(const std::string& name) const {
    const auto it = prescribed_components.find(name);
    return it == prescribed_components.end() ? std::array<bool, 3>{true, true, true} : it->second;
  }
};

// Throws InvalidInputError naming what is wrong: a tetrahedron with an index out of range or a non-positive
// signed volume (its index and volume), an element in no set or in two, a set naming an unknown material,
// a node set with a node out of range, prescribed components for an unknown node set, a material with a non-positive
// C10 or D1, a step naming an unknown node set or giving the wrong number of displacements, non-finite numbers.
void validate(const FemModel& model);

// Signed volume of tetrahedron t (mm^3).
double signed_volume(const FemModel& model, std::size_t t);

}  // namespace ivorybill::fem
