// Notebook 08 — the patagium as an FEM model: a wing's skin fold, here a flat triangle of voxels between shoulder,
// elbow and wrist that stops 3 mm short of the arm's bones (as the CT's fold ends where the flesh thickens), made
// into a slab with its mid-surface inside, meshed by TetGen, given attachments, a leading edge and its ligament,
// and solved by the built-in neo-Hookean solver as the elbow opens 40 degrees; the same model solved by CalculiX
// when `ccx` is installed, and the two compared.
//
// Input:  none (the fold and the wing are made here; pipelines/patagium.yaml does this on a scan).
// Output: in the folder given as second argument (default: notebook_08_out/): wing.inp (CalculiX), wing.msh
//         (Gmsh 4.1), wing_solved.vtu (ParaView: displacement per node); a printed summary.
// Run: build/notebooks/notebook_08_patagium_fem <repository root> [output folder]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "fem/calculix_deck.h"
#include "fem/calculix_results.h"
#include "fem/element_fields.h"
#include "fem/gmsh_msh.h"
#include "fem/membrane_sheet.h"
#include "fem/patagium_model.h"
#include "fem/static_solver.h"
#include "fem/tet_meshing.h"
#include "io/vtu_writer.h"

using namespace ivorybill;

namespace {

const fem::WingJointCentres kRest{{0, 0, 0}, {16, -20, 0}, {36, 0, 0}, {52, 0, 0}};

// The fold's voxel centres: the joint triangle 3 mm in from the humerus and the forearm, 1 mm past the
// shoulder-wrist line.
std::vector<glm::dvec3> fold_voxels() {
  std::vector<glm::dvec3> v;
  const auto left_of = [](const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& p) {
    return glm::cross(glm::normalize(b - a), p - a).z;
  };
  for (double x = 0; x <= 36; x += 1.0)
    for (double y = -20; y <= 2; y += 1.0) {
      const glm::dvec3 p(x, y, 0);
      if (left_of(kRest.shoulder, kRest.elbow, p) > 3.0 && left_of(kRest.elbow, kRest.wrist, p) > 3.0 && y <= 1.0)
        v.push_back(p);
    }
  return v;
}

// The elbow opened by `deg` in the wing's plane: the forearm and the hand turn about the elbow.
fem::WingJointCentres opened(double deg) {
  const double a = deg * M_PI / 180.0;
  const auto turn = [&](const glm::dvec3& p) {
    const glm::dvec3 d = p - kRest.elbow;
    return kRest.elbow + glm::dvec3(std::cos(a) * d.x + std::sin(a) * d.y, -std::sin(a) * d.x + std::cos(a) * d.y, 0);
  };
  return {kRest.shoulder, kRest.elbow, turn(kRest.wrist), turn(kRest.digit)};
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path out = argc > 2 ? argv[2] : "notebook_08_out";
  std::filesystem::create_directories(out);

  // 1. The slab: 1 mm thick, mid-surface edges of 2 mm; TetGen keeps every tetrahedron on one side of it.
  fem::MembraneSheetOptions so;
  so.thickness_mm = 1.0;
  so.edge_mm = 2.0;
  const fem::MembraneSheet sheet = fem::membrane_sheet(fold_voxels(), {0, 0, 1}, so);
  fem::TetMeshOptions mo;
  mo.max_radius_edge = 2.0;
  const fem::TetMeshResult mesh = fem::tetrahedralize_surface(sheet.surface, {}, mo, sheet.interior_triangles);
  std::printf(
      "slab: mid-surface %.0f mm^2, %lld tetrahedra (%lld nodes), worst radius-edge %.2f, worst dihedral "
      "%.1f deg\n",
      sheet.area_mm2, static_cast<long long>(mesh.quality.tetrahedra), static_cast<long long>(mesh.quality.nodes),
      mesh.quality.worst_radius_edge, mesh.quality.worst_min_dihedral_deg);

  // 2. The model: attachments, leading edge, ligament, the elbow opened 40 degrees in steps of at most 15.
  const fem::PatagiumModel pm = fem::patagium_model(mesh.model, kRest, opened(40.0));
  std::printf("model: %s\n", pm.to_json().dump().c_str());
  write_file_atomic(out / "wing.inp", fem::calculix_deck(pm.model));
  write_file_atomic(out / "wing.msh", fem::write_gmsh_msh41(pm.model));

  // 3. The built-in solve.
  const fem::StaticSolution ours = fem::solve_static(pm.model);
  const fem::StaticStepResult& end = ours.steps.back();
  double largest_stretch = 0.0, largest_mises = 0.0;
  for (const fem::ElementField& f : fem::element_fields(pm.model, end.displacement_mm)) {
    largest_stretch = std::max(largest_stretch, f.principal_stretch[2]);
    largest_mises = std::max(largest_mises, f.von_mises_mpa);
  }
  std::printf("built-in solve: %zu steps in %.2f s; largest principal stretch %.3f, von Mises %.3f MPa\n",
              ours.steps.size(), ours.seconds, largest_stretch, largest_mises);
  io::TetGrid grid{pm.model.nodes, {pm.model.tets.begin(), pm.model.tets.end()}, {}, {}, {}};
  io::VtuPointArray u{"displacement_mm", 3, {}};
  for (const glm::dvec3& d : end.displacement_mm) u.values.insert(u.values.end(), {d.x, d.y, d.z});
  grid.point_arrays.push_back(u);
  io::write_vtu(out / "wing_solved.vtu", grid);

  // 4. CalculiX on the same deck, when it is installed.
  if (std::system("command -v ccx > /dev/null 2>&1") != 0) {
    std::printf("ccx is not installed (Debian package calculix-ccx): the comparison is skipped\n");
    return 0;
  }
  const std::string cmd = "cd '" + out.string() + "' && OMP_NUM_THREADS=1 ccx -i wing > ccx.log 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    std::printf("ccx failed; see %s\n", (out / "ccx.log").c_str());
    return 1;
  }
  std::ifstream dat(out / "wing.dat");
  const std::string text((std::istreambuf_iterator<char>(dat)), std::istreambuf_iterator<char>());
  const fem::CalculixResults ccx = fem::parse_calculix_dat(text, (out / "wing.dat").string());
  const fem::CalculixFrame& theirs = ccx.end_of_step(static_cast<int>(pm.model.steps.size()));
  double diff = 0.0, norm = 0.0;
  for (std::size_t n = 0; n < pm.model.nodes.size(); ++n) {
    const glm::dvec3 d = end.displacement_mm[n] - theirs.displacement_mm[n];
    diff += glm::dot(d, d);
    norm += glm::dot(theirs.displacement_mm[n], theirs.displacement_mm[n]);
  }
  std::printf("ccx: relative L2 difference of the displacements %.2e (the same energy on the same elements)\n",
              std::sqrt(diff / norm));
  return std::sqrt(diff / norm) < 1e-3 ? 0 : 1;
}
