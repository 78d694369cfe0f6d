// libFuzzer target: a NIfTI-1 file, .nii or (when the input starts with gzip's magic bytes) .nii.gz.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/nifti.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const bool gzip = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  const auto file = fuzz::write_input(gzip ? "in.nii.gz" : "in.nii", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_nifti_header(file, options); });
  fuzz::expect_handled([&] { io::read_nifti(file, options); });
  return 0;
}
