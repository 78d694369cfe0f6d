// What reading a configuration file strictly takes, shared by pipeline files and sweep files: every problem
// collected with its file, line and key path and reported together; duplicate keys found (yaml-cpp keeps
// the last one silently); unknown keys answered with the nearest known one; numbers read only when they are
// written plainly; paths relative to the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "pipeline/option_value.h"

namespace ivorybill::pipeline {

class ConfigProblems {
 public:
  // `what` names the file's kind in the message: "pipeline configuration", "sweep file".
  ConfigProblems(std::string file, std::string what) : file_(std::move(file)), what_(std::move(what)) {}
  void add(const SourceLocation& where, const std::string& key_path, const std::string& problem);
  void add(int line, const std::string& key_path, const std::string& problem) { add({file_, line}, key_path, problem); }
  void add_at(const YAML::Node& node, const std::string& key_path, const std::string& problem) {
    add(at(node), key_path, problem);
  }
  SourceLocation at(const YAML::Node& node) const { return {file_, line_of(node)}; }
  static int line_of(const YAML::Node& node) { return node.Mark().is_null() ? 0 : node.Mark().line + 1; }
  bool empty() const { return items_.empty(); }
  const std::string& file() const { return file_; }
  // Throws ConfigError listing every problem, when there is one.
  void throw_if_any() const;

 private:
  std::string file_;
  std::string what_;
  std::vector<std::string> items_;
};

// Bounds on a configuration document, far above any real one (the bundled pipelines are under 5 kB and
// 300 nodes) and far below what would keep the reader busy: YAML aliases copy a node by reference, so ten
// anchors that each alias the one before nine times expand to 9^10 nodes from 300 bytes, and every walk
// over the document (duplicate keys, options) then visits each of them.
inline constexpr std::uint64_t kMaxConfigBytes = 1u << 20;  // bytes of the file
inline constexpr std::uint64_t kMaxConfigNodes = 100000;    // nodes, every alias counted as what it expands to
inline constexpr int kMaxConfigDepth = 64;                  // nested mappings and lists

// Parses the first YAML document of `text` (read from `source`, named in messages) after checking it
// against the bounds above in one pass over its events, aliases counted by the size of what they name.
// ConfigError naming the source, the line and the limit when a bound is passed or the text is not YAML.
YAML::Node load_config_yaml(const std::string& text, const std::string& source);
// The same for a file, whose size is checked before it is read.
YAML::Node load_config_file(const std::filesystem::path& file);

// A key given twice in one map is a problem (first line named); recurses into maps and lists.
void find_duplicate_keys(const YAML::Node& node, const std::string& path, ConfigProblems& problems);

// "unknown <what> 'kye' (did you mean key?); known: a, b or c"
std::string unknown_key_message(const std::string& key, const std::vector<std::string>& allowed, const char* what);

std::filesystem::path resolve_relative(const std::filesystem::path& p, const std::filesystem::path& base);

// A regular file, a folder: false, not an exception, when the file system cannot say (a name too long, a
// folder without permission), so that a path a config names is always a problem in words.
bool is_file(const std::filesystem::path& p);
bool is_folder(const std::filesystem::path& p);

// An input path exists; a TIFF stack's printf pattern exists when its folder does.
bool input_exists(const std::filesystem::path& p);

// Configuration files are UTF-8 text: their strings end up in manifests and hashes as JSON, which takes nothing
// else. ConfigError naming the file, the line, the column and the byte otherwise (before the YAML is parsed).
void check_utf8(const std::string& text, const std::filesystem::path& file);

// Numbers as a user writes them: "-12", "0.5", "1e-3" — not "0x1A", "12abc", "inf" or "".
bool parse_plain_integer(const std::string& s, std::int64_t& out);
bool parse_plain_double(const std::string& s, double& out);

}  // namespace ivorybill::pipeline
