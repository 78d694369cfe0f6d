// Helpers shared by the test executables: scratch folders that clean up after themselves, and the paths
// of the source tree and of the built `ivorybill` command.
#pragma once

#include <filesystem>
#include <string>

namespace ivorybill::testing {

// A fresh, empty folder under the system temp dir, removed when the object goes out of scope.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

void write_text(const std::filesystem::path& path, const std::string& text);
void write_bytes(const std::filesystem::path& path, const void* data, std::size_t bytes);

std::filesystem::path source_dir();     // the repository root
std::filesystem::path ivorybill_bin();  // the built command

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// Runs a shell command line, capturing its output.
CommandResult run_command(const std::string& command_line);

// A limit on how long a computation may take (any unit), widened in the sanitized build (IVORYBILL_SANITIZE,
// scripts/sanitize.sh): its instrumented code at -O1 runs 5-15 times slower than the release build (the tiny
// phantom: 0.64 s against 10.3 s), and that build looks for memory errors, not for speed. Hang guards of a
// subprocess, whose time is mostly waiting, need no widening.
double time_limit(double limit);

}  // namespace ivorybill::testing
