#include "core/contained_path.h"

#include <algorithm>
#include <iterator>
#include <system_error>

namespace ivorybill {

std::filesystem::path resolved_path(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  if (ec) absolute = path;
  std::filesystem::path resolved = std::filesystem::weakly_canonical(absolute, ec);
  // weakly_canonical fails only when the file system cannot be asked (permissions, a loop of symlinks):
  // the lexical form is then the best answer, and a loop does not lead anywhere to write.
  return ec ? absolute.lexically_normal() : resolved.lexically_normal();
}

bool lies_within(const std::filesystem::path& path, const std::filesystem::path& folder) {
  const std::filesystem::path p = resolved_path(path), f = resolved_path(folder);
  // Component-wise prefix: "/runs/a" is not inside "/runs/ab". A trailing "" component (from "dir/") is
  // not a component of the folder.
  auto f_end = f.end();
  if (f_end != f.begin() && std::prev(f_end)->empty()) --f_end;
  auto [fi, pi] = std::mismatch(f.begin(), f_end, p.begin(), p.end());
  return fi == f_end;
}

}  // namespace ivorybill
