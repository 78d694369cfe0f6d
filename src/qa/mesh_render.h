// Offscreen renders of surfaces from fixed anatomical views: the skin translucent over the opaque skeleton,
// with a millimetre scale bar and the anatomical direction named at each image edge. Views, lights,
// colours and framing are fixed functions of the inputs, so pictures of two runs can be compared pixel by
// pixel. Orthographic projection: sizes do not depend on depth and the scale bar is exact.
// Needs an X display (ensure_display() is called here); see headless_display.h.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "core/error.h"
#include "core/tri_mesh.h"

namespace ivorybill::qa {

// The camera looks at the specimen from this side: dorsal = from the back, down onto it.
enum class View { dorsal, ventral, left_lateral, right_lateral, anterior, posterior };
std::string_view view_name(View view);  // "dorsal", "left lateral", ...

// The fixed palette (0..1 RGB) of the QA pictures; slice outlines and histogram thresholds use the same.
inline constexpr glm::dvec3 kBoneColour{0.93, 0.89, 0.78};  // ivory
inline constexpr glm::dvec3 kSkinColour{0.91, 0.60, 0.55};  // pinkish, drawn translucent
inline constexpr double kSkinOpacity = 0.35;

struct MeshLayer {
  const TriMesh* mesh = nullptr;  // mm LPS; null or empty: skipped and named in the result and the picture
  glm::dvec3 rgb = kBoneColour;   // 0..1
  double opacity = 1.0;           // 1 opaque; below 1 drawn with depth peeling (order-independent)
  std::string name;               // legend text
};

// Every mesh is empty or missing: there is nothing to draw. Callers put a "missing" panel instead.
class NothingToRenderError : public InvalidInputError {
 public:
  using InvalidInputError::InvalidInputError;
};

struct RenderOptions {
  int width = 800, height = 600;  // PNG size, pixels
  View view = View::dorsal;
  // Specimen axes as unit vectors in LPS (the phantom's truth: anterior +z, left +x, dorsal +y). They must
  // be orthogonal and right-handed (left x dorsal = anterior), as they are for any real specimen.
  glm::dvec3 anterior{0, 0, 1}, left{1, 0, 0}, dorsal{0, 1, 0};
  bool scale_bar = true;           // in mm, bottom left
  bool orientation_labels = true;  // "anterior", "dorsal", ... at the image edges
  std::string title;               // top-left text; empty: "<view> view"
  glm::dvec3 background{0.96, 0.96, 0.96};
  int max_depth_peels = 12;      // enough for skin over bone (a few layers); more costs time
  double margin = 0.08;          // empty border around the meshes, fraction of the image
  std::string validate() const;  // empty when usable
};

struct MeshRenderResult {
  std::vector<std::string> skipped_layers;  // names of null or empty layers
  std::size_t triangles_drawn = 0;
  double mm_per_px = 0;  // picture scale
  double seconds = 0;    // wall time of the render and write
};

// Renders the non-empty layers into `png` (atomic write). Throws NothingToRenderError when all layers are
// empty, InvalidInputError for bad indices or non-finite vertices, DisplayUnavailableError without a
// display, ResourceError when OpenGL fails, IOError when the file cannot be written.
MeshRenderResult render_meshes_png(const std::vector<MeshLayer>& layers, const RenderOptions& options,
                                   const std::filesystem::path& png);

}  // namespace ivorybill::qa
