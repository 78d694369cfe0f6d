// Whether a path stays inside a folder once symlinks are followed: for outputs, which must stay inside
// the run directory, and for the data files a volume header names, which must stay beside the header.
// A lexical check (no "..", not absolute) is not enough: "link/h.csv" leaves the folder when `link` is a
// symlink to somewhere else.
#pragma once

#include <filesystem>

namespace ivorybill {

// `path` made absolute with every symlink of its existing part followed (weakly_canonical); the part
// that does not exist yet is normalised lexically.
std::filesystem::path resolved_path(const std::filesystem::path& path);

// True when `path` is `folder` or lies below it, both resolved as resolved_path() does.
bool lies_within(const std::filesystem::path& path, const std::filesystem::path& folder);

}  // namespace ivorybill
