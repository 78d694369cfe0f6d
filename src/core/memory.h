// Memory facts used to refuse work before it starts rather than be killed halfway.
#pragma once

#include <cstdint>
#include <string>

namespace ivorybill {

// Bytes this process may still allocate: MemAvailable, lowered by a cgroup memory limit when set.
std::uint64_t available_memory_bytes();
// Peak resident set size of this process so far (VmHWM), bytes.
std::uint64_t peak_rss_bytes();
// "1.08 GB" style text, decimal units.
std::string format_bytes(std::uint64_t bytes);

// Throws ResourceError when `bytes` exceeds what is available; `what` says what needs it.
void require_memory(std::uint64_t bytes, const std::string& what);

}  // namespace ivorybill
