#include "pipeline/run_directory.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/contained_path.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/text.h"
#include "pipeline/option_schema.h"

namespace ivorybill::pipeline {
namespace {

constexpr const char* kLockFile = ".lock";

}  // namespace

nlohmann::json read_finished_manifest(const std::filesystem::path& dir) {
  std::filesystem::path file = dir / kManifestFile;
  if (!std::filesystem::exists(file)) return nullptr;
  try {
    auto j = nlohmann::json::parse(read_file(file));
    if (j.is_object() && j.value("status", "") == "complete" && j.contains("config_hash")) return j;
  } catch (const std::exception&) {
  }
  return nullptr;
}

RunDirectory::RunDirectory(std::filesystem::path dir, const std::string& config_hash, const std::string& command_line,
                           bool force)
    : dir_(std::filesystem::absolute(std::move(dir)).lexically_normal()) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw IOError(fmt::format("cannot create run directory {}: {}", dir_.string(), ec.message()));

  std::filesystem::path lock = dir_ / kLockFile;
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw IOError(fmt::format("cannot open {}: {}", lock.string(), std::strerror(errno)));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    std::string holder;
    try {
      holder = read_file(lock);
    } catch (const std::exception&) {
    }
    ::close(lock_fd_);
    lock_fd_ = -1;
    while (!holder.empty() && holder.back() == '\n') holder.pop_back();
    throw IOError(fmt::format("run directory {} is in use by another run ({}); wait for it or choose another --out",
                              dir_.string(), holder.empty() ? "holder unknown" : holder));
  }
  std::string me = fmt::format("pid {} since {}: {}\n", ::getpid(), utc_now(), command_line);
  if (::ftruncate(lock_fd_, 0) == 0) {
    ssize_t ignored = ::write(lock_fd_, me.data(), me.size());
    (void)ignored;
  }

  nlohmann::json previous = read_finished_manifest(dir_);
  if (!previous.is_null() && previous["config_hash"] != config_hash && !force) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw ConfigError(fmt::format(
        "{} holds a finished run of a different configuration (config hash {} there, {} now); choose another "
        "--out or pass --force to replace it",
        dir_.string(), previous["config_hash"].get<std::string>().substr(0, 12), config_hash.substr(0, 12)));
  }
  // From here on the directory is "not finished" until the new manifest lands.
  std::filesystem::remove(dir_ / kManifestFile, ec);
  if (!previous.is_null()) {
    for (const auto& o : previous.value("outputs", nlohmann::json::array())) {
      std::string rel = o.value("path", "");
      if (!rel.empty() && output_file_problem(rel).empty() && lies_within((dir_ / rel).parent_path(), dir_))
        std::filesystem::remove(dir_ / rel, ec);
    }
  }
}

RunDirectory::~RunDirectory() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock; the lock file stays (harmless, reused)
}

std::filesystem::path RunDirectory::output_path(const std::string& relative) const {
  std::string why = output_file_problem(relative);
  if (!why.empty()) throw ConfigError(why);
  std::filesystem::path p = (dir_ / relative).lexically_normal();
  // The name is inside lexically; a symlink on the way ("link/h.csv" with link -> /elsewhere), or the file
  // itself being one, would still put the output elsewhere. Checked before its folder is made (which
  // would follow the link) and again after, so a link made in between is caught as well.
  auto check_inside = [&] {
    if (!lies_within(p, dir_))
      throw ConfigError(
          fmt::format("output '{}' would be written to {}, outside the run directory {}, through a "
                      "symlink; outputs stay inside the run directory (remove the link or choose "
                      "another name)",
                      relative, resolved_path(p).string(), resolved_path(dir_).string()));
  };
  check_inside();
  std::filesystem::create_directories(p.parent_path());
  check_inside();
  return p;
}

void RunDirectory::write_output(const std::string& relative, std::string_view contents) {
  write_file_atomic(output_path(relative), contents);
  record_output(relative);
}

void RunDirectory::record_output(const std::string& relative) {
  std::filesystem::path p = output_path(relative);
  OutputRecord rec{std::filesystem::path(relative).lexically_normal().string(), sha256_file(p),
                   static_cast<std::uint64_t>(std::filesystem::file_size(p))};
  for (auto& o : outputs_) {
    if (o.path == rec.path) {
      o = rec;
      return;
    }
  }
  outputs_.push_back(rec);
}

void RunDirectory::write_manifest(const nlohmann::json& manifest) {
  write_file_atomic(dir_ / kManifestFile, manifest.dump(2) + "\n");
}

}  // namespace ivorybill::pipeline
