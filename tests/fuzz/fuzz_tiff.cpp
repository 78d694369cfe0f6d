// libFuzzer target: a TIFF stack of one slice (a folder holding only the input), read with libtiff.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "fuzz_support.h"
#include "io/tiff_stack.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  static const std::filesystem::path folder = [] {
    auto f = fuzz::work_dir() / "tiff";
    std::filesystem::create_directories(f);
    return f;
  }();
  fuzz::write_input("tiff/s_0000.tif", data, size);
  io::ReadOptions options = fuzz::fuzz_read_options();
  options.spacing = glm::dvec3(0.1, 0.1, 0.2);  // TIFF carries no slice spacing; required
  fuzz::expect_handled([&] { io::read_tiff_stack_header(folder, options); });
  fuzz::expect_handled([&] { io::read_tiff_stack(folder, options, {}); });
  return 0;
}
