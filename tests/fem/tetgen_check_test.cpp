// TetGen's self-intersection check (library, -d) and tetrahedralization (pQ) on meshes built in code, and
// Debian's `tetgen -d` command on the same meshes written as OFF, so "passes tetgen -d" is checked literally.
#include "fem/tetgen_check.h"

#include <algorithm>
#include <regex>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/mesh_writer.h"
#include "support/test_support.h"
#include "surface_fixtures.h"

namespace ivorybill::fem {
namespace {

namespace st = surface::testing;

TriMesh two_overlapping_spheres() {
  return st::concatenate(st::icosphere({{0, 0, 0}, 5.0}, 2), st::icosphere({{6, 0.3, 0.2}, 5.0}, 2));
}

TEST(TetgenCheck, ClosedSphereIsFreeAndTetrahedralizes) {
  TetgenCheckOptions o;
  o.tetrahedralize = true;
  const TetgenCheckResult r = tetgen_check(st::icosphere({{1, 2, 3}, 5.0}, 2), o);
  EXPECT_TRUE(r.detect_ran) << r.error;
  EXPECT_TRUE(r.self_intersection_free);
  EXPECT_TRUE(r.intersecting_triangles.empty());
  EXPECT_TRUE(r.tetrahedralized) << r.error;
  EXPECT_GT(r.tetrahedra, 100);
  EXPECT_TRUE(r.passed(o));
}

TEST(TetgenCheck, OverlappingSpheresAreReported) {
  const TriMesh m = two_overlapping_spheres();
  TetgenCheckOptions o;
  o.tetrahedralize = true;
  const TetgenCheckResult r = tetgen_check(m, o);
  EXPECT_TRUE(r.detect_ran) << r.error;
  EXPECT_FALSE(r.self_intersection_free);
  EXPECT_FALSE(r.passed(o));
  ASSERT_FALSE(r.intersecting_triangles.empty());
  // Every reported triangle lies near the intersection circle (x = 3 for spheres 6 mm apart).
  for (std::int64_t f : r.intersecting_triangles) {
    ASSERT_GE(f, 0);
    ASSERT_LT(f, static_cast<std::int64_t>(m.triangle_count()));
    const auto& t = m.triangles[static_cast<std::size_t>(f)];
    const double x = (m.vertices[t[0]].x + m.vertices[t[1]].x + m.vertices[t[2]].x) / 3.0;
    EXPECT_NEAR(x, 3.0, 2.0);
  }
}

TEST(TetgenCheck, BadInput) {
  EXPECT_THROW(tetgen_check(TriMesh{}), InvalidInputError);
  TriMesh m = st::cube_mesh();
  m.triangles[0][1] = 8;
  EXPECT_THROW(tetgen_check(m), InvalidInputError);
}

// `tetgen -d file.off` prints "No faces are intersecting." or "Found N pairs of faces are intersecting."
int tetgen_command_pairs(const TriMesh& mesh, const ivorybill::testing::ScratchDir& dir, const std::string& name) {
  const auto off = dir / (name + ".off");
  io::write_mesh(off, mesh, io::MeshFormat::off, {{"units", "mm"}});
  const auto r =
      ivorybill::testing::run_command("cd '" + dir.path().string() + "' && tetgen -d '" + off.string() + "' 2>&1");
  std::smatch m;
  if (std::regex_search(r.output, m, std::regex("Found ([0-9]+) pairs of faces are intersecting")))
    return std::stoi(m[1]);
  if (r.output.find("No faces are intersecting") != std::string::npos) return 0;
  ADD_FAILURE() << "unexpected tetgen output (exit " << r.exit_code << "):\n" << r.output;
  return -1;
}

TEST(TetgenCommand, OffFileReadsBackExactly) {
  ivorybill::testing::ScratchDir dir;
  const TriMesh m = st::icosphere({{1.1, -2.3, 3.7}, 5.3}, 2);
  io::write_mesh(dir / "s.off", m, io::MeshFormat::off, {{"units", "mm"}, {"frame", "LPS"}});
  io::MeshMetadata meta;
  const TriMesh back = io::read_mesh(dir / "s.off", &meta);
  ASSERT_EQ(back.vertex_count(), m.vertex_count());
  ASSERT_EQ(back.triangles, m.triangles);
  for (std::size_t i = 0; i < m.vertex_count(); ++i) ASSERT_EQ(back.vertices[i], m.vertices[i]);
  EXPECT_NE(std::find(meta.begin(), meta.end(), std::pair<std::string, std::string>{"frame", "LPS"}), meta.end());
}

TEST(TetgenCommand, AgreesWithTheLibrary) {
  if (ivorybill::testing::run_command("command -v tetgen").exit_code != 0) GTEST_SKIP() << "tetgen not installed";
  ivorybill::testing::ScratchDir dir;
  EXPECT_EQ(tetgen_command_pairs(st::icosphere({{1, 2, 3}, 5.0}, 3), dir, "sphere"), 0);
  EXPECT_GT(tetgen_command_pairs(two_overlapping_spheres(), dir, "spheres"), 0);
}

}  // namespace
}  // namespace ivorybill::fem
