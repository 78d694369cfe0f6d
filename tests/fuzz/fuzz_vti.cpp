// libFuzzer target: a VTK XML image data file (.vti): ivorybill's header parse, then VTK's reader.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/vti.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const auto file = fuzz::write_input("in.vti", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_vti_header(file, options); });
  fuzz::expect_handled([&] { io::read_vti(file, options); });
  return 0;
}
