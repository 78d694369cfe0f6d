// Isosurfaces of a CT volume: the skin or skeleton surface where the HU field crosses an isovalue.
// Output: TriMesh in mm, LPS (the volume's geometry applied: origin, spacing and direction), indexed with
// shared vertices, triangles counter-clockwise seen from outside. "Inside" is where HU > isovalue (tissue
// against air for the skin, bone against soft tissue for the skeleton), so normals point towards lower HU.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

enum class IsosurfaceMethod {
  flying_edges,  // vtkFlyingEdges3D: marching-cubes topology, fastest on a dense volume (0.41 s/1 Mtri,
                 // docs/building.md)
  openvdb,       // openvdb::tools::volumeToMesh on a sparse band around the surface; supports adaptivity
};

// "flying_edges" / "openvdb"; ConfigError naming the allowed values otherwise.
IsosurfaceMethod parse_isosurface_method(const std::string& name);
std::string to_string(IsosurfaceMethod method);

struct IsosurfaceOptions {
  IsosurfaceMethod method = IsosurfaceMethod::flying_edges;
  double isovalue_hu = 0.0;  // HU; e.g. -500 for skin against air, +300 for bone
  // 0..1, openvdb only: 0 = uniform voxel-size polygons, 1 = fewest. Strong: on a 20-voxel sphere 0.1
  // already gives ~1/15 of the triangles and ~3 % less volume.
  double openvdb_adaptivity = 0.0;

  std::string validate() const;  // empty when valid, else what is wrong
};

// Throws InvalidInputError when the volume is empty or the isovalue selects no surface
// ("isovalue X HU selects no surface; field range is a…b HU"); ConfigError on invalid options;
// CancelledError when `progress` asks to stop.
TriMesh extract_isosurface(const Volume& field, const IsosurfaceOptions& options,
                           const ProgressCallback& progress = {});

}  // namespace ivorybill::surface
