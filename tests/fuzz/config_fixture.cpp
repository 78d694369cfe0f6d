#include "config_fixture.h"

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "fuzz_support.h"

namespace ivorybill::fuzz {

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) std::abort();  // the source tree is where CMake said it is
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

const fs::path& config_dir() {
  static const fs::path dir = [] {
    const fs::path d = work_dir() / "config";
    fs::create_directories(d);
    std::string voxels(2 * 4 * 4 * 4, '\0');
    write_text_file(d / "ct.nrrd",
                    "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 4 4\n"
                    "space directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: (0,0,0)\nendian: little\n"
                    "encoding: raw\n\n" +
                        voxels);
    const std::string pipeline = read_text(fs::path(IVORYBILL_SOURCE_DIR) / "pipelines" / "reconstruct.yaml");
    write_text_file(d / "base.yaml", std::regex_replace(pipeline, std::regex("\ninput: [^\n]*"), "\ninput: ct.nrrd"));
    return d;
  }();
  return dir;
}

}  // namespace ivorybill::fuzz
