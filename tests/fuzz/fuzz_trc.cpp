// libFuzzer target: an OpenSim .trc marker file (in memory).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "motion/trc_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_handled([&] { motion::parse_trc(text, "fuzz.trc"); });
  return 0;
}
