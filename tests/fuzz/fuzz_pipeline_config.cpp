// libFuzzer target: a pipeline file (YAML), read and validated by load_pipeline, then resolved to YAML and
// hashed as `ivorybill plan` and `run` do. Its folder holds "ct.nrrd" (config_fixture.h).
#include <cstddef>
#include <cstdint>

#include "config_fixture.h"
#include "fuzz_support.h"
#include "pipeline/pipeline_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  fuzz::config_dir();
  const auto file = fuzz::write_input("config/pipeline.yaml", data, size);
  fuzz::expect_handled([&] {
    const pipeline::PipelineConfig config = pipeline::load_pipeline(file);
    config.resolved_yaml();
    config.hash();
  });
  return 0;
}
