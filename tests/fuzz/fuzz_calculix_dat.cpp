// libFuzzer target: the results (.dat) CalculiX ccx writes (in memory).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fem/calculix_results.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_handled([&] { fem::parse_calculix_dat(text, "fuzz.dat"); });
  return 0;
}
