// 3D Slicer markups: named points (landmarks, joint centres) read from and written to the two formats
// Slicer uses.
//  - .mrk.json (Slicer 4.11+): {"markups": [{"coordinateSystem": "LPS"|"RAS", "controlPoints":
//    [{"label": ..., "position": [x, y, z]}, ...]}, ...]}; every markup list in the file is read.
//  - .fcsv (older Slicer): '#' header lines, one of them "# CoordinateSystem = 0|1|LPS|RAS" (0 = RAS,
//    1 = LPS; absent = RAS, Slicer's default), then one point per line: id,x,y,z,ow,ox,oy,oz,vis,sel,lock,
//    label,desc,associatedNodeID (only id, x, y, z and label are used).
// Points are returned in LPS mm, the project's frame (RAS -> LPS negates x and y).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::io {

struct MarkupPoint {
  std::string label;         // the point's name (e.g. "l_humerus", "l_elbow")
  glm::dvec3 position{0.0};  // mm, LPS
};

// Reads a .mrk.json or .fcsv file (chosen by the name's ending). Throws IOError when the file cannot be
// read and InvalidInputError naming the file, the line or JSON field and the bad value otherwise
// (unknown coordinate system, non-numeric or non-finite coordinate, missing position, no points at all).
std::vector<MarkupPoint> read_slicer_markups(const std::filesystem::path& file);

// The same from text already in memory; `name` is used in error messages.
std::vector<MarkupPoint> parse_mrk_json(std::string_view text, const std::string& name);
std::vector<MarkupPoint> parse_fcsv(std::string_view text, const std::string& name);

// The .mrk.json text of one fiducial list (coordinateSystem "LPS", positions as given), which Slicer 4.11+
// opens; list_name becomes the markup's "name".
std::string format_mrk_json(const std::vector<MarkupPoint>& points, const std::string& list_name);
// Writes format_mrk_json atomically. IOError when the folder is not writable.
void write_mrk_json(const std::filesystem::path& file, const std::vector<MarkupPoint>& points,
                    const std::string& list_name);

}  // namespace ivorybill::io
