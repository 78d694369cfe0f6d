// libFuzzer target: a DICOM series of one file (a folder holding only the input), read with GDCM.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "fuzz_support.h"
#include "io/dicom_series.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  static const std::filesystem::path folder = [] {
    auto f = fuzz::work_dir() / "dicom";
    std::filesystem::create_directories(f);
    return f;
  }();
  fuzz::write_input("dicom/slice.dcm", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_dicom_series_header(folder, options); });
  fuzz::expect_handled([&] { io::read_dicom_series(folder, options, {}); });
  return 0;
}
