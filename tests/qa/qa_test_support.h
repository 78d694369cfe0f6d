// Fixtures shared by the qa tests: tiny meshes built in code and pixel statistics of PNG renders.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include <glm/glm.hpp>

#include "core/tri_mesh.h"
#include "qa/png_image.h"

namespace ivorybill::qa::testing {

// Icosphere (subdivided icosahedron) of the given radius, CCW from outside.
TriMesh make_sphere(double radius, glm::dvec3 centre, int subdivisions = 3);
// Axis-aligned box with the given half extents, CCW from outside.
TriMesh make_box(glm::dvec3 centre, glm::dvec3 half_extent);

// Fraction of pixels exactly equal to colour.
double fraction_of(const RgbImage& image, Rgb8 colour);
// Mean absolute difference per channel (0..255) and the largest one.
struct ImageDifference {
  double mean = 0;
  int max = 0;
  double fraction_differing = 0;
};
ImageDifference compare(const RgbImage& a, const RgbImage& b);

// When IVORYBILL_QA_KEEP names a folder, test pictures are copied there to be looked at.
void keep_for_viewing(const std::filesystem::path& png);

}  // namespace ivorybill::qa::testing
