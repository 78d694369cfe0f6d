// libFuzzer target: a marker CSV file (in memory), read as millimetres.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "motion/marker_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_handled([&] { motion::parse_marker_csv(text, "fuzz.csv", motion::LengthUnit::mm); });
  return 0;
}
