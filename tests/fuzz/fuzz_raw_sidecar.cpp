// libFuzzer target: the JSON sidecar of a raw volume ("scan.raw.json"), with a fixed 128-byte "scan.raw"
// beside it (4 x 4 x 4 int16).
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "fuzz_support.h"
#include "io/raw_sidecar.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  static const std::filesystem::path raw = [] {
    fuzz::write_fixed_data_files();
    auto f = fuzz::work_dir() / "scan.raw";
    std::filesystem::copy_file(fuzz::work_dir() / "data.raw", f, std::filesystem::copy_options::overwrite_existing);
    return f;
  }();
  fuzz::write_input("scan.raw.json", data, size);
  const io::ReadOptions options = fuzz::fuzz_read_options();
  fuzz::expect_handled([&] { io::read_raw_header(raw, options); });
  fuzz::expect_handled([&] { io::read_raw(raw, options); });
  return 0;
}
