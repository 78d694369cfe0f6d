// The patagium's voxels in a CT: the skin fold between shoulder, elbow and wrist (thesis 2.3.3), found as the
// skin-mask voxels that
//   - lie over the triangle the three joint centres span, within `edge_margin_mm` of it in its plane (the fold
//     reaches a little past the shoulder-wrist line, its leading edge) and within `plane_reach_mm` of the plane;
//   - are not bone;
//   - are thinnest across the triangle's plane (their thinnest direction within `max_normal_angle_deg` of its
//     normal): the flesh's own surface voxels read thin along lines tangent to the flesh, in any direction;
//   - are thinner than `max_thickness_mm` by the partial-volume thickness of volume/local_thickness.h (the
//     line integral of the fill fraction across the sheet), which sees a 1.2 mm fold in a 1 mm scan where a
//     binary mask cannot: the arm's flesh around the bones is several times thicker and is left out;
// and the largest 26-connected piece of them. Its thickness (median and spread of the partial-volume
// thickness over its voxels) is what the FEM mesh is built with unless a configured value replaces it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/progress.h"

namespace ivorybill::fem {

struct PatagiumVoxelOptions {
  double max_thickness_mm = 3.0;  // thinner than the arm's flesh (>= 8 mm across in birds of this size)
  double edge_margin_mm = 4.0;    // in-plane reach past the joint triangle's edges
  double plane_reach_mm = 6.0;    // distance from the triangle's plane
  double air_hu = -1000.0;        // fill fraction 0 and 1 of the thickness measure (the histogram's peaks)
  double tissue_hu = 60.0;
  double max_normal_angle_deg = 50.0;  // the 13 sampled directions are at most ~30 deg from any normal
  double min_fill_fraction = 0.2;      // of the air-tissue contrast; 1 = the skin mask alone
  std::int64_t min_voxels = 20;        // fewer is "no patagium"
  std::string validate() const;        // "" when valid
};

struct PatagiumVoxels {
  std::string wing;                    // "l" or "r", for messages
  std::vector<std::size_t> voxels;     // linear indices in the scan's grid, ascending
  std::vector<glm::dvec3> centres_mm;  // their centres, mm LPS
  std::vector<float> thickness_mm;     // the partial-volume thickness of each
  double median_thickness_mm = 0.0, p05_thickness_mm = 0.0, p95_thickness_mm = 0.0;
  std::int64_t candidates = 0;  // skin voxels over the triangle, not bone (before the thickness test)
  std::int64_t pieces = 0;      // connected pieces of thin voxels; the largest is kept
  double volume_mm3 = 0.0;
  nlohmann::json to_json() const;
};

// skin and bone are on the CT's grid or crops of it (non-zero labels: inside). InvalidInputError when they are not,
// when the three centres are (nearly) collinear (a fully folded or straightened wing has no triangle), or when fewer
// than min_voxels thin voxels are found (the message gives the candidates and the thickness limit); ConfigError for bad
// options.
PatagiumVoxels patagium_voxels(const Volume& hu, const LabelMap& skin, const LabelMap& bone, const std::string& wing,
                               const glm::dvec3& shoulder, const glm::dvec3& elbow, const glm::dvec3& wrist,
                               const PatagiumVoxelOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace ivorybill::fem
