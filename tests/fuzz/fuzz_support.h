// What the libFuzzer targets of tests/fuzz share: a folder of their own per process for readers that take a
// path, the fixed files some inputs point at, and the read options every volume target uses.
//
// A target runs one reader on one input and catches ivorybill::Error (ConfigError, InvalidInputError, IOError,
// ResourceError, ...): those are the answers a reader should give to bad input. Anything else -- a crash, a
// sanitizer report, another exception escaping, a timeout, running out of memory -- is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "core/error.h"
#include "io/volume_reader.h"

namespace ivorybill::fuzz {

// The process's own empty folder under the system's temporary folder, created on first use and removed
// (with everything in it) when the process exits.
const std::filesystem::path& work_dir();

// Writes `size` bytes to `name` in work_dir() (replacing the file) and returns its path.
std::filesystem::path write_input(const std::string& name, const std::uint8_t* data, std::size_t size);
void write_text_file(const std::filesystem::path& path, std::string_view text);

// A volume read may need at most this much: large enough for any seed, small enough that a header declaring
// a huge volume is refused by the reader's memory check instead of exhausting libFuzzer's -rss_limit_mb.
constexpr std::uint64_t fuzz_memory_limit_bytes = 16ull << 20;
io::ReadOptions fuzz_read_options();

// 4 x 4 x 4 int16 voxels (128 bytes) and their gzip stream, written once into work_dir() as "data.raw" and
// "data.raw.gz": the detached data files that the NHDR, MetaImage and raw-sidecar seeds name.
void write_fixed_data_files();

void report_handled(const Error& e);

// True when the environment sets IVORYBILL_FUZZ_VERBOSE: the targets then print each error they catch, to
// see how far the seeds get (`IVORYBILL_FUZZ_VERBOSE=1 build-fuzz/fuzz/fuzz_nrrd SEED...`).
bool verbose();

// Runs `read` and swallows ivorybill::Error.
template <class F>
void expect_handled(F&& read) {
  try {
    read();
  } catch (const Error& e) {
    if (verbose()) report_handled(e);
  }
}

}  // namespace ivorybill::fuzz
