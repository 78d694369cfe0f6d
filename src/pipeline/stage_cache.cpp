#include "pipeline/stage_cache.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <random>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/text.h"
#include "pipeline/artifact_codec.h"

namespace ivorybill::pipeline {
namespace fs = std::filesystem;
namespace {

constexpr const char* kEntryFile = "entry.json";
constexpr const char* kEntryFormat = "ivorybill-cache-entry/1";

// A unique folder name under tmp/ for this process and call.
std::string temporary_name(const std::string& key) {
  static std::atomic<unsigned> counter{0};
  static const unsigned salt = std::random_device{}();
  return fmt::format("{}.{}.{:x}.{}", key.substr(0, 16), ::getpid(), salt, counter++);
}

// Moves a folder aside and deletes it, so no reader ever sees it half deleted.
void remove_entry(const fs::path& entry, const fs::path& tmp_dir) {
  std::error_code ec;
  const fs::path aside = tmp_dir / (entry.filename().string() + ".removed." + std::to_string(::getpid()));
  fs::create_directories(tmp_dir, ec);
  fs::rename(entry, aside, ec);
  fs::remove_all(ec ? entry : aside, ec);
}

void sync_folder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

StageCache::StageCache(fs::path dir, std::uint64_t max_bytes) : dir_(std::move(dir)), max_bytes_(max_bytes) {
  std::error_code ec;
  for (const char* sub : {"entries", "locks", "tmp"}) {
    fs::create_directories(dir_ / sub, ec);
    if (ec) throw IOError(fmt::format("stage cache {}: cannot create {}: {}", dir_.string(), sub, ec.message()));
  }
}

fs::path StageCache::entry_dir(const std::string& key) const { return dir_ / "entries" / key; }

StageCache::KeyLock::~KeyLock() {
  if (fd_ >= 0) ::close(fd_);
}

StageCache::KeyLock StageCache::lock(const std::string& key) const {
  const fs::path file = dir_ / "locks" / (key + ".lock");
  const int fd = ::open(file.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd < 0) throw IOError(fmt::format("stage cache: cannot open lock {}", file.string()));
  while (::flock(fd, LOCK_EX) != 0) {
    if (errno != EINTR) {
      ::close(fd);
      throw IOError(fmt::format("stage cache: cannot lock {}", file.string()));
    }
  }
  return KeyLock(fd);
}

CacheLookup StageCache::find(const std::string& key) const {
  const fs::path entry = entry_dir(key);
  if (!fs::exists(entry / kEntryFile)) return {};
  try {
    const nlohmann::json e = nlohmann::json::parse(read_file(entry / kEntryFile));
    if (e.value("format", "") != kEntryFormat || e.value("key", "") != key)
      throw InvalidInputError("entry.json is not an entry for this key");
    auto verified = [&](const nlohmann::json& f) {
      const fs::path file = entry / f.at("file").get<std::string>();
      std::string bytes = read_file(file);
      if (bytes.size() != f.at("bytes").get<std::uint64_t>() || sha256_hex(bytes) != f.at("sha256").get<std::string>())
        throw InvalidInputError(fmt::format("{} does not match its recorded sha256", file.string()));
      return bytes;
    };
    StageResult r;
    for (const auto& a : e.at("artifacts")) {
      const ArtifactCodec* codec = codec_named(a.at("type").get<std::string>());
      if (!codec) throw InvalidInputError(fmt::format("unknown artifact type '{}'", a.at("type").get<std::string>()));
      const std::string bytes = verified(a);
      r.artifacts.emplace_back(a.at("name").get<std::string>(),
                               codec->decode(bytes, (entry / a.at("file").get<std::string>()).string()));
    }
    for (const auto& o : e.at("outputs")) {
      verified(o);
      r.outputs.emplace_back(o.at("path").get<std::string>(), entry / o.at("file").get<std::string>());
    }
    r.metrics = nlohmann::json::parse(verified(e.at("metrics")));
    r.warnings = e.at("warnings").get<std::vector<std::string>>();
    r.computed_seconds = e.value("computed_seconds", 0.0);
    std::error_code ec;
    fs::last_write_time(entry / kEntryFile, fs::file_time_type::clock::now(), ec);  // least recently used
    return {std::move(r), ""};
  } catch (const std::exception& ex) {
    remove_entry(entry, dir_ / "tmp");
    return {std::nullopt,
            fmt::format("cache entry {} was damaged and is recomputed: {}", key.substr(0, 12), ex.what())};
  }
}

std::string StageCache::store(const std::string& key, const std::string& stage, const StageResult& result) const {
  std::vector<const ArtifactCodec*> codecs;
  for (const auto& [name, value] : result.artifacts) {
    const ArtifactCodec* c = codec_for(value);
    if (!c) return fmt::format("not cached: artifact '{}' has a type the cache cannot store", name);
    codecs.push_back(c);
  }
  const fs::path tmp = dir_ / "tmp" / temporary_name(key);
  try {
    nlohmann::json e = {{"format", kEntryFormat},
                        {"key", key},
                        {"stage", stage},
                        {"created_utc", utc_now()},
                        {"computed_seconds", result.computed_seconds},
                        {"warnings", result.warnings}};
    std::uint64_t total = 0;
    auto put = [&](const std::string& relative, std::string_view bytes) {
      const fs::path file = tmp / relative;
      fs::create_directories(file.parent_path());
      write_file_atomic(file, bytes);
      total += bytes.size();
      return nlohmann::json{{"file", relative}, {"sha256", sha256_hex(bytes)}, {"bytes", bytes.size()}};
    };
    e["artifacts"] = nlohmann::json::array();
    for (std::size_t i = 0; i < result.artifacts.size(); ++i) {
      const auto& [name, value] = result.artifacts[i];
      nlohmann::json f = put("artifacts/" + name + ".bin", codecs[i]->encode(value));
      f["name"] = name;
      f["type"] = codecs[i]->type;
      e["artifacts"].push_back(f);
    }
    e["outputs"] = nlohmann::json::array();
    for (const auto& [relative, source] : result.outputs) {
      nlohmann::json f = put("outputs/" + relative, read_file(source));
      f["path"] = relative;
      e["outputs"].push_back(f);
    }
    e["metrics"] = put("metrics.json", result.metrics.dump());
    e["bytes"] = total;
    write_file_atomic(tmp / kEntryFile, e.dump(1) + "\n");
    if (!known_bytes_) known_bytes_ = size_bytes();
    std::error_code ec;
    fs::rename(tmp, entry_dir(key), ec);  // fails when another process stored the same key first: keep theirs
    if (ec)
      fs::remove_all(tmp, ec);
    else
      *known_bytes_ += total;
    sync_folder(dir_ / "entries");
  } catch (const std::exception& ex) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    return fmt::format("not cached: {}", ex.what());
  }
  if (max_bytes_ && *known_bytes_ > max_bytes_) evict();
  return "";
}

std::uint64_t StageCache::size_bytes() const {
  std::uint64_t total = 0;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(dir_ / "entries", ec)) {
    try {
      total += nlohmann::json::parse(read_file(d.path() / kEntryFile)).value("bytes", std::uint64_t{0});
    } catch (const std::exception&) {
    }
  }
  return total;
}

std::size_t StageCache::evict() const {
  std::error_code ec;
  const auto now = fs::file_time_type::clock::now();
  for (const auto& d : fs::directory_iterator(dir_ / "tmp", ec)) {
    std::error_code e2;
    const auto t = fs::last_write_time(d.path(), e2);
    if (!e2 && now - t > std::chrono::hours(1)) fs::remove_all(d.path(), e2);
  }
  if (max_bytes_ == 0) return 0;
  struct Entry {
    fs::path dir;
    fs::file_time_type used;
    std::uint64_t bytes;
  };
  std::vector<Entry> entries;
  std::uint64_t total = 0;
  for (const auto& d : fs::directory_iterator(dir_ / "entries", ec)) {
    try {
      const auto bytes = nlohmann::json::parse(read_file(d.path() / kEntryFile)).value("bytes", std::uint64_t{0});
      entries.push_back({d.path(), fs::last_write_time(d.path() / kEntryFile), bytes});
      total += bytes;
    } catch (const std::exception&) {
      // An entry being removed by another process, or damaged: find() deals with it.
    }
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.used < b.used; });
  std::size_t removed = 0;
  for (const auto& e : entries) {
    if (total <= max_bytes_) break;
    remove_entry(e.dir, dir_ / "tmp");
    // A process holding this lock still computes alone; one arriving later may compute the same entry
    // again, and the second store is dropped (the rename into place fails): wasted work, never a mix.
    fs::remove(dir_ / "locks" / (e.dir.filename().string() + ".lock"), ec);
    total -= e.bytes;
    ++removed;
  }
  known_bytes_ = total;
  return removed;
}

std::string build_identity() {
  struct stat st {};
  if (::stat("/proc/self/exe", &st) != 0) return IVORYBILL_VERSION;
  return fmt::format("{}:{}:{}.{}", IVORYBILL_VERSION, st.st_size, st.st_mtim.tv_sec, st.st_mtim.tv_nsec);
}

}  // namespace ivorybill::pipeline
