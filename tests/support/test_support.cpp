#include "support/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>

namespace ivorybill::testing {

ScratchDir::ScratchDir() {
  std::random_device rd;
  path_ = std::filesystem::temp_directory_path() /
          ("ivorybill_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  write_bytes(path, text.data(), text.size());
}

void write_bytes(const std::filesystem::path& path, const void* data, std::size_t bytes) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  if (!out) throw std::runtime_error("test could not write " + path.string());
}

// The build tree's paths, unless the environment names others (to test an installed command).
static std::filesystem::path env_or(const char* name, const char* built_in) {
  const char* v = std::getenv(name);
  return v ? v : built_in;
}

std::filesystem::path source_dir() { return env_or("IVORYBILL_SOURCE_DIR", IVORYBILL_SOURCE_DIR); }
std::filesystem::path ivorybill_bin() { return env_or("IVORYBILL_BIN", IVORYBILL_BIN); }

CommandResult run_command(const std::string& command_line) {
  CommandResult result;
  std::string full = command_line + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run " + command_line);
  std::array<char, 4096> buffer{};
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

double time_limit(double limit) {
#ifdef IVORYBILL_SANITIZED_BUILD
  return 15.0 * limit;
#else
  return limit;
#endif
}

}  // namespace ivorybill::testing
