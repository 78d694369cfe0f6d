#include "io/mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "core/error.h"

namespace ivorybill::io {

MappedFileRange::MappedFileRange(const std::filesystem::path& file, std::uint64_t offset, std::uint64_t length) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IOError(fmt::format("cannot open {}: {}", file.string(), std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    throw IOError(fmt::format("cannot get the size of {}: {}", file.string(), std::strerror(e)));
  }
  const auto file_bytes = static_cast<std::uint64_t>(st.st_size);
  if (offset > file_bytes || length > file_bytes - offset) {
    ::close(fd);
    throw InvalidInputError(fmt::format("{}: bytes {} … {} lie past the end of the file ({} bytes)", file.string(),
                                        offset, offset + length, file_bytes));
  }
  length_ = static_cast<std::size_t>(length);
  if (length_ == 0) {
    ::close(fd);
    return;
  }
  const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
  const std::uint64_t start = offset - offset % page;
  mapping_bytes_ = static_cast<std::size_t>(offset + length - start);
  // MAP_POPULATE reads the pages in one go (far fewer faults than touching them one by one).
  mapping_ = ::mmap(nullptr, mapping_bytes_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, static_cast<off_t>(start));
  const int e = errno;
  ::close(fd);  // the mapping keeps the file
  if (mapping_ == MAP_FAILED) {
    mapping_ = nullptr;
    throw IOError(fmt::format("cannot map {} bytes of {}: {}", length, file.string(), std::strerror(e)));
  }
  ::madvise(mapping_, mapping_bytes_, MADV_SEQUENTIAL);
  data_ = static_cast<const unsigned char*>(mapping_) + (offset - start);
}

MappedFileRange::~MappedFileRange() {
  if (mapping_) ::munmap(mapping_, mapping_bytes_);
}

}  // namespace ivorybill::io
