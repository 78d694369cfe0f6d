// libFuzzer target: an attached NRRD (.nrrd), header and voxels in one file; raw or gzip encoding.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/nrrd.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const auto file = fuzz::write_input("in.nrrd", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_nrrd_header(file, options); });
  fuzz::expect_handled([&] { io::read_nrrd(file, options); });
  fuzz::expect_handled([&] { io::read_label_map(file, options); });
  return 0;
}
