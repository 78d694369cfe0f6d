// Connected components of a triangle mesh (mm, LPS) and filtering by rule: the reconstruct stage keeps every
// real bone and drops specks of noise and the inner (cavity) surfaces of hollow bones.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/tri_mesh.h"

namespace ivorybill::surface {

struct MeshComponent {
  std::int64_t triangles = 0;
  std::int64_t vertices = 0;
  double area_mm2 = 0.0;
  double enclosed_volume_mm3 = 0.0;  // signed: negative for an inward-facing (cavity) surface
};

struct ComponentLabels {
  std::vector<std::int32_t> triangle_component;  // #F, component id per triangle
  std::vector<MeshComponent> components;         // by id, largest |volume| first
};

// Components connected through shared vertices (weld first if the mesh is a triangle soup).
ComponentLabels label_components(const TriMesh& mesh);

// One mesh per component, ordered as label_components orders them; vertices renumbered compactly.
std::vector<TriMesh> split_components(const TriMesh& mesh);

struct ComponentFilter {
  bool drop_negative_volume = false;  // drop inward-facing components (cavity walls)
  double min_volume_mm3 = 0.0;        // drop components with |enclosed volume| below this, mm^3
  std::int64_t min_triangles = 0;     // drop components with fewer triangles
  std::int64_t keep_largest = 0;      // then keep at most this many (largest |volume|); 0 = no limit

  std::string validate() const;
};

struct ComponentFilterResult {
  TriMesh mesh;
  std::int64_t components_before = 0;
  std::int64_t components_kept = 0;
  double dropped_volume_mm3 = 0.0;  // sum of |volume| of the dropped components

  nlohmann::json to_json() const;
};

// InvalidInputError when nothing is left ("... drops all N components"), so no empty mesh is written.
ComponentFilterResult filter_components(const TriMesh& mesh, const ComponentFilter& filter);

}  // namespace ivorybill::surface
