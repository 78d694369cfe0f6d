// libFuzzer target: a detached NRRD header (.nhdr); the seeds name the fixed data files beside it
// ("data.raw", "data.raw.gz": 4 x 4 x 4 int16, fuzz_support.h).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/nrrd.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  fuzz::write_fixed_data_files();
  const auto file = fuzz::write_input("in.nhdr", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_nrrd_header(file, options); });
  fuzz::expect_handled([&] { io::read_nrrd(file, options); });
  return 0;
}
