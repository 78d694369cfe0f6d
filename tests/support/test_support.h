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

std::filesystem::path source_dir();    // the repository root
std::filesystem::path ivorybill_bin();  // the built command

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};
// Runs a shell command line, capturing its output.
CommandResult run_command(const std::string& command_line);

}  // namespace ivorybill::testing
