#include "pipeline/stages/patagium_report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "fem/tet_boundary.h"
#include "qa/chart.h"
#include "qa/distance_map.h"
#include "qa/headless_display.h"
#include "qa/joint_render.h"
#include "qa/vertex_colour_render.h"

namespace ivorybill::pipeline::stages {
namespace {

const char* wing_name(const std::string& side) { return side == "l" ? "left" : "right"; }

void add_image(StageContext& c, nlohmann::json& images, const std::string& file, const std::string& caption) {
  c.run_dir.record_output("report/" + file);
  images.push_back({{"file", file}, {"caption", caption}});
}

// The membrane's outer surface over all its nodes (the interior ones are unused by the triangles), at `nodes`.
TriMesh membrane_surface(const fem::FemModel& m, const std::vector<glm::dvec3>& nodes) {
  TriMesh s;
  s.vertices = nodes;
  s.triangles = fem::boundary_triangles(m);
  return s;
}

// Square to the wing's plane through shoulder, elbow and wrist, from the specimen's dorsal side, anterior up the
// picture as far as the plane allows: the membrane's whole area in view whatever the wing's pose.
qa::RenderOptions wing_view(const rig::SpecimenAxes& axes, const fem::WingJointCentres& w) {
  glm::dvec3 normal = glm::normalize(glm::cross(w.elbow - w.shoulder, w.wrist - w.shoulder));
  if (glm::dot(normal, axes.dorsal) < 0.0) normal = -normal;
  glm::dvec3 anterior = axes.anterior - glm::dot(axes.anterior, normal) * normal;
  if (glm::length(anterior) < 1e-6) anterior = glm::cross(normal, axes.left);
  anterior = glm::normalize(anterior);
  qa::RenderOptions o;
  o.width = 800, o.height = 600;
  o.view = qa::View::dorsal;
  o.dorsal = normal, o.anterior = anterior, o.left = glm::cross(normal, anterior);
  return o;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

// Counts as a histogram's outline: each non-empty bin's count at its centre (a log axis has no zero).
qa::XySeries histogram_series(const std::vector<std::int64_t>& counts, double first, double width,
                              const std::string& name) {
  qa::XySeries s{name, {}, 0, true, true};
  for (std::size_t b = 0; b < counts.size(); ++b)
    if (counts[b] > 0)
      s.points.push_back({first + width * (static_cast<double>(b) + 0.5), static_cast<double>(counts[b])});
  return s;
}

void quality_chart(StageContext& c, const WingPatagium& wing, const fem::TetMeshQuality& q,
                   const fem::TetMeshOptions& bounds, nlohmann::json& images) {
  qa::XyChart re;
  re.title = "radius-edge ratio";
  re.x_axis.title = "circumradius / shortest edge (last bin: 5 and above)";
  re.y_axis = {"tetrahedra", true, {}, {}};
  re.series.push_back(histogram_series(q.radius_edge_histogram, 0.5, 0.25, "tetrahedra"));
  re.spans.push_back({qa::XySpan::Along::x, bounds.max_radius_edge, {}, "above the bound", {230, 120, 100}, 0.25});
  qa::XyChart di;
  di.title = "dihedral angles (6 per tetrahedron)";
  di.x_axis = {"angle (deg)", false, 0.0, 180.0};
  di.y_axis = {"angles", true, {}, {}};
  di.series.push_back(histogram_series(q.dihedral_histogram, 0.0, 10.0, "angles"));
  di.spans.push_back({qa::XySpan::Along::x, {}, bounds.min_dihedral_deg, "below the target", {230, 120, 100}, 0.25});
  if (re.series[0].points.empty() || di.series[0].points.empty()) return;
  const std::string file = fmt::format("patagium_{}_mesh_quality.png", wing.side);
  qa::write_scene_png(
      qa::grid_scene({qa::xy_chart_scene(re), qa::xy_chart_scene(di)}, 2,
                     fmt::format("{} wing's patagium: {} tetrahedra", wing_name(wing.side), q.tetrahedra)),
      c.run_dir.output_path("report/" + file));
  add_image(
      c, images, file,
      fmt::format("The {} wing's FEM mesh quality: radius-edge ratios (worst {:.2f}; {} of {} tetrahedra above "
                  "the bound {:g}) and dihedral angles (smallest {:.1f} deg; {} tetrahedra with one below "
                  "{:g} deg). The few bad tetrahedra sit at the slab's rim, where its walls meet the faces.",
                  wing_name(wing.side), q.worst_radius_edge, q.above_radius_edge_bound, q.tetrahedra,
                  bounds.max_radius_edge, q.worst_min_dihedral_deg, q.below_dihedral_bound, bounds.min_dihedral_deg));
}

void attachments_picture(StageContext& c, const WingPatagium& wing, nlohmann::json& images) {
  const fem::FemModel& m = wing.model.model;
  std::vector<glm::dvec3> rgb(m.nodes.size(), glm::dvec3(0.80));
  qa::VertexColourOptions o;
  o.render = wing_view(wing.axes, wing.rest);
  o.title = fmt::format("{} wing: attachments", wing_name(wing.side));
  o.legend.emplace_back("free", glm::dvec3(0.80));
  std::size_t colour = 0;
  std::vector<std::string> counts;
  for (const fem::NodeSet& set : m.node_sets) {
    const glm::dvec3 col = qa::categorical_colour(colour++);
    for (std::int32_t n : set.nodes) rgb[static_cast<std::size_t>(n)] = col;
    o.legend.emplace_back(set.name, col);
    counts.push_back(fmt::format("{} {}", set.name, set.nodes.size()));
  }
  const std::string file = fmt::format("patagium_{}_attachments.png", wing.side);
  qa::render_vertex_colours_png(membrane_surface(m, m.nodes), rgb, o, c.run_dir.output_path("report/" + file));
  add_image(c, images, file,
            fmt::format("The {} wing's membrane in the first pose, seen square to the shoulder-elbow-wrist plane: "
                        "nodes moved with each bone, the leading edge (the propatagial ligament) and the free "
                        "nodes (node counts: {}).",
                        wing_name(wing.side), fmt::join(counts, ", ")));
}

// One field on the membrane in both shapes, on one colour scale.
void field_pictures(StageContext& c, const WingPatagium& wing, const std::vector<glm::dvec3>& solved,
                    const std::vector<double>& at_nodes, double lo, double hi, const std::string& what,
                    const std::string& short_name, const std::string& key, nlohmann::json& images) {
  const fem::FemModel& m = wing.model.model;
  std::vector<glm::dvec3> rgb;
  rgb.reserve(at_nodes.size());
  for (double v : at_nodes) rgb.push_back(qa::viridis((v - lo) / (hi - lo)));
  for (const bool second : {false, true}) {
    qa::VertexColourOptions o;
    o.render = wing_view(wing.axes, second ? *wing.moved : wing.rest);
    o.title = fmt::format("{}: {}, {}", wing_name(wing.side), short_name, second ? "solved" : "first pose");
    o.colour_bar = what;
    o.bar_min = lo, o.bar_max = hi;
    const std::string file =
        fmt::format("patagium_{}_{}_{}.png", wing.side, key, second ? "second_pose" : "first_pose");
    qa::render_vertex_colours_png(membrane_surface(m, second ? solved : m.nodes), rgb, o,
                                  c.run_dir.output_path("report/" + file));
    add_image(c, images, file,
              fmt::format("The {} wing's membrane coloured by its {} at the solved second pose (each node the mean of "
                          "its tetrahedra; the scale's top is the 99th percentile), drawn on the {} shape and seen "
                          "square to the wing's plane.",
                          wing_name(wing.side), what, second ? "solved" : "first pose's"));
  }
}

void chord_chart(StageContext& c, const WingPatagium& wing, const fem::StaticSolution& solution,
                 const std::vector<double>& chord_mm, nlohmann::json& images) {
  qa::XyChart ch;
  ch.title = fmt::format("{} wing: the ligament's chord over the load steps", wing_name(wing.side));
  ch.x_axis.title = "load step (0: first pose)";
  ch.y_axis.title = "length (mm)";
  qa::XySeries ligament{"ligament chord, solved", {}, 0, true, true};
  for (std::size_t k = 0; k < chord_mm.size(); ++k) ligament.points.push_back({static_cast<double>(k), chord_mm[k]});
  const auto k_end = static_cast<double>(solution.steps.size());
  qa::XySeries rig{"shoulder-wrist, rig (the two poses)", {}, 1, true, true, true};
  rig.points = {{0.0, glm::length(wing.rest.wrist - wing.rest.shoulder)},
                {k_end, glm::length(wing.moved->wrist - wing.moved->shoulder)}};
  ch.series = {ligament, rig};
  const std::string file = fmt::format("patagium_{}_chord.png", wing.side);
  qa::write_xy_chart_png(ch, c.run_dir.output_path("report/" + file));
  add_image(c, images, file,
            fmt::format("The {} wing's ligament chord (its leading edge's end nodes, insertion to insertion) at each "
                        "load step's end, beside the rig's shoulder-wrist distance in the two poses: {:.1f} to {:.1f} "
                        "mm against {:.1f} to {:.1f} mm.",
                        wing_name(wing.side), chord_mm.front(), chord_mm.back(), rig.points[0].y, rig.points[1].y));
}

}  // namespace

nlohmann::json write_patagium_mesh_pictures(StageContext& c, const WingPatagium& wing,
                                            const fem::TetMeshQuality& quality, const fem::TetMeshOptions& bounds) {
  nlohmann::json images = nlohmann::json::array();
  quality_chart(c, wing, quality, bounds, images);
  try {
    attachments_picture(c, wing, images);
  } catch (const qa::DisplayUnavailableError& e) {
    c.warnings.push_back(std::string("patagium attachment picture not rendered: ") + e.what());
  }
  return images;
}

nlohmann::json write_patagium_solution_pictures(StageContext& c, const WingPatagium& wing,
                                                const fem::StaticSolution& solution,
                                                const std::vector<fem::ElementField>& fields,
                                                const std::vector<double>& chord_mm) {
  nlohmann::json images = nlohmann::json::array();
  chord_chart(c, wing, solution, chord_mm, images);
  const fem::FemModel& m = wing.model.model;
  std::vector<double> stretch, mises;
  for (const fem::ElementField& f : fields) stretch.push_back(f.principal_stretch[2]), mises.push_back(f.von_mises_mpa);
  const std::vector<double> stretch_nodes = fem::node_means(m, stretch, 1.0), mises_nodes = fem::node_means(m, mises);
  std::vector<glm::dvec3> solved = m.nodes;
  for (std::size_t n = 0; n < solved.size(); ++n) solved[n] += solution.steps.back().displacement_mm[n];
  try {
    const double stretch_top = std::max(percentile(stretch_nodes, 0.99), 1.0 + 1e-3);
    field_pictures(c, wing, solved, stretch_nodes, 1.0, stretch_top, "largest principal stretch", "stretch", "stretch",
                   images);
    const double mises_top = std::max(percentile(mises_nodes, 0.99), 1e-9);
    field_pictures(c, wing, solved, mises_nodes, 0.0, mises_top, "von Mises stress (MPa)", "von Mises", "von_mises",
                   images);
  } catch (const qa::DisplayUnavailableError& e) {
    c.warnings.push_back(std::string("patagium field pictures not rendered: ") + e.what());
  }
  return images;
}

}  // namespace ivorybill::pipeline::stages
