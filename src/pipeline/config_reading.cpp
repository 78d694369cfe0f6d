#include "pipeline/config_reading.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <regex>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text.h"

namespace ivorybill::pipeline {

void ConfigProblems::add(const SourceLocation& where, const std::string& key_path, const std::string& problem) {
  items_.push_back(fmt::format("{}: {}: {}", where.text(), key_path, problem));
}

void ConfigProblems::throw_if_any() const {
  if (items_.empty()) return;
  std::string msg = fmt::format("{} problem{} in the {}:", items_.size(), items_.size() == 1 ? "" : "s", what_);
  for (const auto& i : items_) msg += "\n  " + i;
  throw ConfigError(msg);
}

namespace {

// Counts the nodes of a document as they arrive from the parser, an alias as the size of the node it
// names (kept per anchor when that node ends), and stops at the first event past a bound.
class ExpansionCounter : public YAML::EventHandler {
 public:
  explicit ExpansionCounter(std::string source) : source_(std::move(source)) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { leaf(mark, anchor); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    auto it = sizes_.find(anchor);
    add(mark, it == sizes_.end() ? 1 : it->second, true);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor, const std::string&) override {
    leaf(mark, anchor);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    open(mark, anchor);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    open(mark, anchor);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Open {
    YAML::anchor_t anchor;
    std::uint64_t nodes_before;
  };
  void leaf(const YAML::Mark& mark, YAML::anchor_t anchor) {
    add(mark, 1, false);
    if (anchor != YAML::NullAnchor) sizes_[anchor] = 1;
  }
  void open(const YAML::Mark& mark, YAML::anchor_t anchor) {
    if (static_cast<int>(open_.size()) >= kMaxConfigDepth)
      throw ConfigError(
          fmt::format("{}:{}: mappings and lists are nested more than {} deep; a configuration is "
                      "refused past that limit",
                      source_, mark.line + 1, kMaxConfigDepth));
    open_.push_back({anchor, nodes_});
    add(mark, 1, false);
  }
  void close() {
    if (open_.empty()) return;
    const Open o = open_.back();
    open_.pop_back();
    if (o.anchor != YAML::NullAnchor) sizes_[o.anchor] = nodes_ - o.nodes_before;
  }
  void add(const YAML::Mark& mark, std::uint64_t n, bool alias) {
    nodes_ += n;
    if (nodes_ > kMaxConfigNodes)
      throw ConfigError(fmt::format(
          "{}:{}: the document expands to more than {} nodes{}; a configuration is refused past that limit (YAML "
          "aliases that refer to each other multiply the nodes: write the values out, or alias less)",
          source_, mark.line + 1, kMaxConfigNodes,
          alias ? " with the alias here counted as the nodes it repeats" : ""));
  }

  std::string source_;
  std::vector<Open> open_;
  std::unordered_map<YAML::anchor_t, std::uint64_t> sizes_;
  std::uint64_t nodes_ = 0;
};

}  // namespace

YAML::Node load_config_yaml(const std::string& text, const std::string& source) {
  if (text.size() > kMaxConfigBytes)
    throw ConfigError(fmt::format("{}: {} bytes; a configuration is refused past the limit of {} bytes", source,
                                  text.size(), kMaxConfigBytes));
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    ExpansionCounter counter(source);
    parser.HandleNextDocument(counter);
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}:{}: not valid YAML: {}", source, e.mark.line + 1, e.msg));
  }
}

YAML::Node load_config_file(const std::filesystem::path& file) {
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
  if (!ec && bytes > kMaxConfigBytes)
    throw ConfigError(fmt::format("{}: {} bytes; a configuration is refused past the limit of {} bytes", file.string(),
                                  bytes, kMaxConfigBytes));
  const std::string text = read_file(file);
  check_utf8(text, file);
  return load_config_yaml(text, file.string());
}

void find_duplicate_keys(const YAML::Node& node, const std::string& path, ConfigProblems& problems) {
  if (node.IsMap()) {
    std::map<std::string, int> first_line;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : "?";
      const std::string child = path.empty() ? key : path + "." + key;
      auto [pos, inserted] = first_line.emplace(key, ConfigProblems::line_of(it->first));
      if (!inserted)
        problems.add_at(it->first, child, fmt::format("duplicate key (first given on line {}); keep one", pos->second));
      find_duplicate_keys(it->second, child, problems);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      find_duplicate_keys(node[i], fmt::format("{}[{}]", path, i), problems);
  }
}

std::string unknown_key_message(const std::string& key, const std::vector<std::string>& allowed, const char* what) {
  const std::string near = nearest_word(key, allowed);
  return fmt::format("unknown {} '{}'{}; known: {}", what, key,
                     near.empty() ? "" : fmt::format(" (did you mean {}?)", near), join_alternatives(allowed, ", "));
}

std::filesystem::path resolve_relative(const std::filesystem::path& p, const std::filesystem::path& base) {
  return (p.is_absolute() ? p : base / p).lexically_normal();
}

bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

bool is_folder(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_directory(p, ec);
}

bool input_exists(const std::filesystem::path& p) {
  if (p.string().find('%') != std::string::npos) return is_folder(p.parent_path());
  std::error_code ec;
  return std::filesystem::exists(p, ec);
}

void check_utf8(const std::string& text, const std::filesystem::path& file) {
  // RFC 3629: no overlong forms, no surrogates (U+D800..U+DFFF), nothing above U+10FFFF.
  int line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < text.size();) {
    const auto b = static_cast<unsigned char>(text[i]);
    std::size_t length = 0;
    unsigned char low = 0x80, high = 0xBF;  // allowed range of the second byte
    if (b < 0x80) {
      length = 1;
    } else if (b >= 0xC2 && b <= 0xDF) {
      length = 2;
    } else if (b >= 0xE0 && b <= 0xEF) {
      length = 3;
      if (b == 0xE0) low = 0xA0;
      if (b == 0xED) high = 0x9F;
    } else if (b >= 0xF0 && b <= 0xF4) {
      length = 4;
      if (b == 0xF0) low = 0x90;
      if (b == 0xF4) high = 0x8F;
    }
    bool valid = length > 0 && i + length <= text.size();
    for (std::size_t k = 1; valid && k < length; ++k) {
      const auto c = static_cast<unsigned char>(text[i + k]);
      valid = k == 1 ? (c >= low && c <= high) : (c >= 0x80 && c <= 0xBF);
    }
    if (!valid)
      throw ConfigError(
          fmt::format("{}:{}: byte 0x{:02X} at column {} is not UTF-8 text; configuration files are UTF-8",
                      file.string(), line, b, i - line_start + 1));
    if (b == '\n') {
      ++line;
      line_start = i + 1;
    }
    i += length;
  }
}

bool parse_plain_integer(const std::string& s, std::int64_t& out) {
  static const std::regex integer("^[-+]?[0-9]+$");
  if (!std::regex_match(s, integer)) return false;
  errno = 0;
  out = std::strtoll(s.c_str(), nullptr, 10);
  return errno == 0;
}

bool parse_plain_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

}  // namespace ivorybill::pipeline
