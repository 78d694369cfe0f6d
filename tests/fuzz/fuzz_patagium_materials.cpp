// libFuzzer target: the patagium's materials file (YAML, in memory), read and checked by
// patagium_materials_from_yaml; bad input must end in ivorybill's InvalidInputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fem/patagium_materials.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_handled([&] { fem::patagium_materials_from_yaml(text, "materials.yaml"); });
  return 0;
}
