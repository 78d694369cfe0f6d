// The stage cache: what a stage produced (its artifacts, metrics, warnings and output files), stored under
// the stage's content key so that another run with the same options and the same upstream reuses it
// instead of computing again — ten smoothing settings read and threshold the volume once.
//
//   DIR/entries/<key>/entry.json     written last: stage, every file with its sha256 and size
//   DIR/entries/<key>/artifacts/<name>.bin, outputs/<path>, metrics.json
//   DIR/locks/<key>.lock             flock held while one process computes the entry
//   DIR/tmp/                         entries being written; renamed into entries/ when complete
//
// An entry is built in tmp/ and renamed into place, so it is complete or absent. On use every file is
// hashed again: a damaged or partial entry is removed and the stage computed again, never used. Size is
// bounded: after each store the least recently used entries are removed (a hit touches entry.json).
// Processes share a cache safely; two that need the same missing entry wait for one to compute it.
#pragma once

#include <any>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace ivorybill::pipeline {

// What a stage left behind, enough to replay it in another run.
struct StageResult {
  std::vector<std::pair<std::string, std::any>> artifacts;  // as held in an ArtifactStore
  nlohmann::json metrics = nlohmann::json::object();
  std::vector<std::string> warnings;
  // Output files relative to the run directory, with where the file is now (the run directory when
  // storing, the cache entry when found).
  std::vector<std::pair<std::string, std::filesystem::path>> outputs;
  double computed_seconds = 0;  // how long the stage took when it was computed
};

struct CacheLookup {
  std::optional<StageResult> result;
  std::string problem;  // why an entry that existed was not used ("" when absent or used)
};

class StageCache {
 public:
  // Creates DIR if needed. max_bytes 0: unbounded.
  StageCache(std::filesystem::path dir, std::uint64_t max_bytes);

  const std::filesystem::path& dir() const { return dir_; }

  // Exclusive per-key lock (flock; the kernel drops it if the process dies). Hold it from lookup to store.
  class KeyLock {
   public:
    KeyLock(KeyLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
    KeyLock(const KeyLock&) = delete;
    KeyLock& operator=(const KeyLock&) = delete;
    ~KeyLock();

   private:
    friend class StageCache;
    explicit KeyLock(int fd) : fd_(fd) {}
    int fd_ = -1;
  };
  KeyLock lock(const std::string& key) const;

  // The entry for `key`, verified; a damaged one is removed and reported in `problem`.
  CacheLookup find(const std::string& key) const;

  // Stores a result. Returns "" or why it was not stored (an artifact type without a codec, a write that
  // failed — a full disk): the cache is an optimisation, so a failed store never fails the run.
  std::string store(const std::string& key, const std::string& stage, const StageResult& result) const;

  // Removes least recently used entries (and their lock files) until the cache holds at most max_bytes, and
  // leftovers of writers that died (tmp/ older than an hour). Returns the number of entries removed. A store
  // calls it when this process's count of the cache's size passes the bound.
  std::size_t evict() const;

  std::uint64_t size_bytes() const;

 private:
  std::filesystem::path entry_dir(const std::string& key) const;
  std::filesystem::path dir_;
  std::uint64_t max_bytes_;
  // What this process believes the cache holds: counted once, then kept up to date with its own stores, so
  // that a store scans the entries only when the bound may be exceeded (a scan reads every entry.json).
  // Other processes' stores make it low; the scan that eviction does corrects it.
  mutable std::optional<std::uint64_t> known_bytes_;
};

// An identity of the running executable (version, size, modification time): a rebuilt ivorybill never
// reuses entries a different build computed.
std::string build_identity();

}  // namespace ivorybill::pipeline
