// libFuzzer target: a MetaImage header with its data attached (ElementDataFile = LOCAL) or in the fixed data
// files beside it ("data.raw", "data.raw.gz", fuzz_support.h).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/metaimage.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  fuzz::write_fixed_data_files();
  const auto file = fuzz::write_input("in.mha", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_metaimage_header(file, options); });
  fuzz::expect_handled([&] { io::read_metaimage(file, options); });
  return 0;
}
