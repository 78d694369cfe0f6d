// Mirroring across a plane (mm, LPS): the reflected copy of a mesh, and the replacement of one side of
// a closed mesh by the mirror image of the other (e.g. the real left wing, which held lead and damage,
// rebuilt from the right).
#pragma once

#include "core/plane.h"
#include "core/tri_mesh.h"

namespace ivorybill::surface {

// Every vertex reflected across `plane`, every triangle reversed so the normals still point out.
TriMesh reflect_mesh(const TriMesh& mesh, const Plane& plane);

enum class KeepSide {
  positive,  // keep dot(normal, x - point) >= 0 (with a normal toward +L in LPS: the specimen's left)
  negative,  // keep the other side
};

struct MirrorHalfOptions {
  // Vertices within this distance of the plane are moved onto it, so the cut does not leave slivers
  // thinner than it and the seam is welded through them (mm).
  double snap_mm = 1e-3;
};

// Clips `mesh` at the plane, keeps the chosen half, reflects it and joins both halves along the plane:
// the cut vertices (edge intersections and vertices within snap_mm) lie exactly on the plane and are
// shared by the two halves, so a closed, manifold, outward-oriented input gives a closed, manifold,
// outward-oriented result that is exactly symmetric. Parts wholly on the dropped side disappear;
// parts wholly on the kept side are duplicated as mirror images. Triangles lying in the plane are dropped.
// InvalidInputError on an empty mesh or when nothing lies on the kept side; ConfigError on snap_mm < 0.
TriMesh mirror_half(const TriMesh& mesh, const Plane& plane, KeepSide keep, const MirrorHalfOptions& options = {});

}  // namespace ivorybill::surface
