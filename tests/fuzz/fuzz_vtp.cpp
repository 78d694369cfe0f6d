// libFuzzer target: a VTK XML PolyData surface (.vtp), read by read_mesh and with its point arrays.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "io/mesh_writer.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  const auto file = fuzz::write_input("in.vtp", data, size);
  fuzz::expect_handled([&] {
    io::MeshMetadata metadata;
    io::read_mesh(file, &metadata);
  });
  fuzz::expect_handled([&] {
    io::VertexArrays arrays;
    io::read_vtp_with_arrays(file, arrays);
  });
  return 0;
}
