// libFuzzer target: 3D Slicer markups, the input parsed as .mrk.json and as .fcsv (both in memory).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz_support.h"
#include "io/slicer_markups.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_handled([&] { io::parse_mrk_json(text, "fuzz.mrk.json"); });
  fuzz::expect_handled([&] { io::parse_fcsv(text, "fuzz.fcsv"); });
  return 0;
}
