// libFuzzer target: a sweep file (YAML), read, validated and expanded by load_sweep (max_runs enforced),
// then its first run's pipeline loaded. Its folder holds "base.yaml" and "ct.nrrd" (config_fixture.h).
#include <cstddef>
#include <cstdint>

#include "config_fixture.h"
#include "fuzz_support.h"
#include "pipeline/sweep_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ivorybill;
  fuzz::config_dir();
  const auto file = fuzz::write_input("config/sweep.yaml", data, size);
  fuzz::expect_handled([&] {
    const pipeline::SweepConfig sweep = pipeline::load_sweep(file);
    sweep.hash();
    if (!sweep.runs.empty()) pipeline::load_run_config(sweep, sweep.runs.front());
  });
  return 0;
}
