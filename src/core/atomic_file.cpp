#include "core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill {
namespace {

std::string errno_text() { return std::strerror(errno); }

void fsync_folder(const std::filesystem::path& folder) {
  int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;  // best effort: some file systems refuse to open folders
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::filesystem::path destination) : destination_(std::move(destination)) {
  std::random_device rd;
  temporary_ = destination_;
  temporary_ += fmt::format(".{:08x}.tmp", rd());
  fd_ = ::open(temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IOError(fmt::format("cannot create {}: {}", temporary_.string(), errno_text()));
}

AtomicFileWriter::~AtomicFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(temporary_.c_str());
  }
}

void AtomicFileWriter::write(const void* data, std::size_t bytes) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    ssize_t n = ::write(fd_, p, bytes);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IOError(fmt::format("cannot write {}: {}", temporary_.string(), errno_text()));
    }
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
}

void AtomicFileWriter::commit() {
  if (::fsync(fd_) != 0) throw IOError(fmt::format("cannot flush {}: {}", temporary_.string(), errno_text()));
  if (::close(fd_) != 0) {
    fd_ = -1;
    ::unlink(temporary_.c_str());
    throw IOError(fmt::format("cannot close {}: {}", temporary_.string(), errno_text()));
  }
  fd_ = -1;
  if (::rename(temporary_.c_str(), destination_.c_str()) != 0) {
    std::string why = errno_text();
    ::unlink(temporary_.c_str());
    throw IOError(fmt::format("cannot rename {} to {}: {}", temporary_.string(), destination_.string(), why));
  }
  fsync_folder(destination_.parent_path());
}

void write_file_atomic(const std::filesystem::path& destination, std::string_view contents) {
  AtomicFileWriter writer(destination);
  writer.write(contents);
  writer.commit();
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(fmt::format("cannot open {}: {}", path.string(), errno_text()));
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IOError(fmt::format("cannot read {}", path.string()));
  return data;
}

}  // namespace ivorybill
