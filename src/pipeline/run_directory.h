// A run directory: the one place a run writes. It is locked for the run's lifetime (flock, released by
// the kernel even when the process is killed), a finished run of another configuration is not replaced
// without --force, every output is written atomically and recorded with sha256 and size, and the
// manifest is removed at the start and written last — so a directory without a valid manifest is
// never mistaken for a finished run.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace ivorybill::pipeline {

struct OutputRecord {
  std::string path;  // relative to the run directory
  std::string sha256;
  std::uint64_t bytes = 0;
};

inline constexpr const char* kManifestFile = "manifest.json";

// The manifest of a finished run in `dir`, or null json when there is none or it is not valid.
nlohmann::json read_finished_manifest(const std::filesystem::path& dir);

class RunDirectory {
 public:
  // Creates (if needed) and locks `dir`. Throws IOError naming the holder when another run has it, and
  // ConfigError when it holds a finished run whose config hash differs from `config_hash` (unless `force`).
  RunDirectory(std::filesystem::path dir, const std::string& config_hash, const std::string& command_line, bool force);
  ~RunDirectory();
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  const std::filesystem::path& path() const { return dir_; }

  // Absolute path for an output file given relative to the run directory; creates its folder. Throws
  // ConfigError when `relative` escapes the directory.
  std::filesystem::path output_path(const std::string& relative) const;
  // Writes an output atomically and records it.
  void write_output(const std::string& relative, std::string_view contents);
  // Records an output that a writer has already written atomically at output_path(relative).
  void record_output(const std::string& relative);
  const std::vector<OutputRecord>& outputs() const { return outputs_; }

  // Writes manifest.json atomically; call last.
  void write_manifest(const nlohmann::json& manifest);

 private:
  std::filesystem::path dir_;
  int lock_fd_ = -1;
  std::vector<OutputRecord> outputs_;
};

}  // namespace ivorybill::pipeline
