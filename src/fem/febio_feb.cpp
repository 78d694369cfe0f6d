#include "fem/febio_feb.h"

#include <algorithm>
#include <array>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "core/text.h"

namespace ivorybill::fem {

FebioElastic febio_neo_hookean_constants(const NeoHookean& material) {
  const double mu = material.shear_modulus_mpa();
  const double k = material.bulk_modulus_mpa();
  return {9.0 * k * mu / (3.0 * k + mu), (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu))};
}

namespace {

std::string control(const FebioOptions& options, const char* indent) {
  const double dt = 1.0 / options.time_steps;
  std::string out = fmt::format("{0}<Control>\n", indent);
  out += fmt::format(
      "{0}\t<analysis>STATIC</analysis>\n{0}\t<time_steps>{1}</time_steps>\n"
      "{0}\t<step_size>{2:.17g}</step_size>\n{0}\t<plot_level>PLOT_MAJOR_ITRS</plot_level>\n",
      indent, options.time_steps, dt);
  out += fmt::format(
      "{0}\t<time_stepper type=\"default\">\n{0}\t\t<max_retries>5</max_retries>\n"
      "{0}\t\t<opt_iter>10</opt_iter>\n{0}\t\t<dtmin>{1:.17g}</dtmin>\n{0}\t\t<dtmax>{2:.17g}</dtmax>\n"
      "{0}\t</time_stepper>\n",
      indent, dt / 100.0, dt);
  out += fmt::format(
      "{0}\t<solver type=\"solid\">\n{0}\t\t<max_refs>15</max_refs>\n{0}\t\t<dtol>0.001</dtol>\n"
      "{0}\t\t<etol>0.01</etol>\n{0}\t\t<rtol>0</rtol>\n{0}\t\t<lstol>0.9</lstol>\n"
      "{0}\t\t<qn_method type=\"BFGS\">\n{0}\t\t\t<max_ups>10</max_ups>\n{0}\t\t</qn_method>\n"
      "{0}\t</solver>\n{0}</Control>\n",
      indent);
  return out;
}

// The boundary conditions of one step and the node data maps they need.
struct StepText {
  std::string boundary;
  std::string mesh_data;
};

StepText step_conditions(const FemModel& m, std::size_t k, int load_controller, const char* indent) {
  static const char* const axes[3] = {"x", "y", "z"};
  const LoadStep& step = m.steps[k];
  const LoadStep* previous = k > 0 ? &m.steps[k - 1] : nullptr;
  StepText out;
  for (const auto& [set, target] : step.displacement_mm) {
    std::vector<glm::dvec3> value = target;
    if (previous) {
      const auto it = previous->displacement_mm.find(set);
      if (it != previous->displacement_mm.end())
        for (std::size_t i = 0; i < value.size(); ++i) value[i] -= it->second[i];
    }
    const std::array<bool, 3> prescribed = m.components_of(set);
    for (int a = 0; a < 3; ++a) {
      if (!prescribed[static_cast<std::size_t>(a)]) continue;  // a free component gets no condition
      const std::string name = xml_escape(fmt::format("{}_{}_u{}", step.name, set, axes[a]));
      bool uniform = true;
      for (const glm::dvec3& u : value) uniform = uniform && u[a] == value.front()[a];
      std::string value_text;
      if (uniform) {
        value_text =
            fmt::format("<value lc=\"{}\">{:.17g}</value>", load_controller, value.empty() ? 0.0 : value.front()[a]);
      } else {
        value_text = fmt::format("<value lc=\"{}\" type=\"map\">{}</value>", load_controller, name);
        out.mesh_data +=
            fmt::format("\t\t<NodeData name=\"{}\" node_set=\"{}\" data_type=\"scalar\">\n", name, xml_escape(set));
        for (std::size_t i = 0; i < value.size(); ++i)
          out.mesh_data += fmt::format("\t\t\t<node lid=\"{}\">{:.17g}</node>\n", i + 1, value[i][a]);
        out.mesh_data += "\t\t</NodeData>\n";
      }
      out.boundary += fmt::format(
          "{0}\t<bc name=\"{1}\" node_set=\"{2}\" type=\"prescribed displacement\">\n{0}\t\t<dof>{3}</dof>\n"
          "{0}\t\t{4}\n{0}\t\t<relative>{5}</relative>\n{0}\t</bc>\n",
          indent, name, xml_escape(set), axes[a], value_text, previous ? 1 : 0);
    }
  }
  return out;
}

}  // namespace

std::string write_febio_feb(const FemModel& m, const FebioOptions& options) {
  if (options.time_steps < 1)
    throw ConfigError(fmt::format("FEBio export: time_steps is {}; it must be >= 1", options.time_steps));
  validate(m);
  std::string out = "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<febio_spec version=\"4.0\">\n";
  out += "\t<Module type=\"solid\"/>\n";
  out += control(options, "\t");

  out += "\t<Material>\n";
  for (std::size_t i = 0; i < m.materials.size(); ++i) {
    const NeoHookean& mat = m.materials[i];
    const FebioElastic c = febio_neo_hookean_constants(mat);
    // Density in t/mm^3 (1000 kg/m^3), the mm-N-MPa unit; a static analysis does not use it.
    out += fmt::format(
        "\t\t<material id=\"{}\" name=\"{}\" type=\"neo-Hookean\">\n\t\t\t<density>1e-09</density>\n"
        "\t\t\t<E>{:.17g}</E>\n\t\t\t<v>{:.17g}</v>\n\t\t</material>\n",
        i + 1, xml_escape(mat.name), c.youngs_modulus_mpa, c.poissons_ratio);
  }
  out += "\t</Material>\n";

  out += "\t<Mesh>\n\t\t<Nodes name=\"ALL_NODES\">\n";
  for (std::size_t v = 0; v < m.nodes.size(); ++v)
    out += fmt::format("\t\t\t<node id=\"{}\">{:.17g},{:.17g},{:.17g}</node>\n", v + 1, m.nodes[v].x, m.nodes[v].y,
                       m.nodes[v].z);
  out += "\t\t</Nodes>\n";
  for (const ElementSet& s : m.element_sets) {
    out += fmt::format("\t\t<Elements type=\"tet4\" name=\"{}\">\n", xml_escape(s.name));
    for (std::int32_t e : s.elements) {
      const Tet4& t = m.tets[static_cast<std::size_t>(e)];
      out += fmt::format("\t\t\t<elem id=\"{}\">{},{},{},{}</elem>\n", e + 1, t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1);
    }
    out += "\t\t</Elements>\n";
  }
  for (const NodeSet& s : m.node_sets) {
    out += fmt::format("\t\t<NodeSet name=\"{}\">", xml_escape(s.name));
    for (std::size_t i = 0; i < s.nodes.size(); ++i) out += fmt::format("{}{}", i ? "," : "", s.nodes[i] + 1);
    out += "</NodeSet>\n";
  }
  out += "\t</Mesh>\n\t<MeshDomains>\n";
  for (const ElementSet& s : m.element_sets)
    out += fmt::format("\t\t<SolidDomain name=\"{}\" mat=\"{}\"/>\n", xml_escape(s.name), xml_escape(s.material));
  out += "\t</MeshDomains>\n";

  std::vector<StepText> steps;
  const bool several = m.steps.size() > 1;
  for (std::size_t k = 0; k < m.steps.size(); ++k)
    steps.push_back(step_conditions(m, k, static_cast<int>(k + 1), several ? "\t\t\t" : "\t"));
  std::string mesh_data;
  for (const StepText& s : steps) mesh_data += s.mesh_data;
  if (!mesh_data.empty()) out += "\t<MeshData>\n" + mesh_data + "\t</MeshData>\n";
  if (!several) {
    out += "\t<Boundary>\n" + (steps.empty() ? std::string() : steps.front().boundary) + "\t</Boundary>\n";
  } else {
    out += "\t<Step>\n";
    for (std::size_t k = 0; k < m.steps.size(); ++k) {
      out += fmt::format("\t\t<step id=\"{}\" name=\"{}\">\n", k + 1, xml_escape(m.steps[k].name));
      out += control(options, "\t\t\t");
      out += "\t\t\t<Boundary>\n" + steps[k].boundary + "\t\t\t</Boundary>\n\t\t</step>\n";
    }
    out += "\t</Step>\n";
  }

  // Load controller k ramps step k linearly over its unit of time, 0 before and 1 after.
  out += "\t<LoadData>\n";
  for (std::size_t k = 0; k < std::max<std::size_t>(m.steps.size(), 1); ++k)
    out += fmt::format(
        "\t\t<load_controller id=\"{0}\" name=\"LC{0}\" type=\"loadcurve\">\n\t\t\t<interpolate>LINEAR</interpolate>\n"
        "\t\t\t<extend>CONSTANT</extend>\n\t\t\t<points>\n\t\t\t\t<pt>{1},0</pt>\n\t\t\t\t<pt>{0},1</pt>\n"
        "\t\t\t</points>\n\t\t</load_controller>\n",
        k + 1, k);
  out += "\t</LoadData>\n";
  out +=
      "\t<Output>\n\t\t<plotfile type=\"febio\">\n\t\t\t<var type=\"displacement\"/>\n\t\t\t<var type=\"stress\"/>\n"
      "\t\t</plotfile>\n\t\t<logfile>\n\t\t\t<node_data data=\"ux;uy;uz\" delim=\",\"/>\n\t\t</logfile>\n"
      "\t</Output>\n</febio_spec>\n";
  return out;
}

}  // namespace ivorybill::fem
