#include "core/memory.h"

#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill {
namespace {

std::uint64_t read_kib_field(const char* file, const std::string& field) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field, 0) == 0) {
      std::istringstream s(line.substr(field.size()));
      std::uint64_t kib = 0;
      s >> kib;
      return kib * 1024;
    }
  }
  return 0;
}

std::uint64_t cgroup_headroom() {
  std::ifstream max_file("/sys/fs/cgroup/memory.max"), cur_file("/sys/fs/cgroup/memory.current");
  std::string max_text;
  std::uint64_t current = 0;
  if (!(max_file >> max_text) || max_text == "max" || !(cur_file >> current)) return UINT64_MAX;
  std::uint64_t limit = std::stoull(max_text);
  return limit > current ? limit - current : 0;
}

}  // namespace

std::uint64_t available_memory_bytes() {
  std::uint64_t avail = read_kib_field("/proc/meminfo", "MemAvailable:");
  return std::min(avail, cgroup_headroom());
}

std::uint64_t peak_rss_bytes() { return read_kib_field("/proc/self/status", "VmHWM:"); }

std::string format_bytes(std::uint64_t bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  double v = static_cast<double>(bytes);
  int u = 0;
  while (v >= 1000.0 && u < 6) {
    v /= 1000.0;
    ++u;
  }
  return u == 0 ? fmt::format("{} B", bytes) : fmt::format("{:.3g} {}", v, units[u]);
}

void require_memory(std::uint64_t bytes, const std::string& what) {
  std::uint64_t avail = available_memory_bytes();
  if (bytes > avail)
    throw ResourceError(fmt::format("{} needs {} but only {} of memory is available", what, format_bytes(bytes),
                                    format_bytes(avail)));
}

}  // namespace ivorybill
