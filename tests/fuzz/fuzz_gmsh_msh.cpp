// libFuzzer target: a Gmsh MSH 4.1 ASCII mesh (in memory).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fem/gmsh_msh.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_handled([&] { fem::read_gmsh_msh41(text); });
  return 0;
}
