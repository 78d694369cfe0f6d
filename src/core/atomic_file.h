// Atomic file output: data goes to a temporary file in the destination's folder, is flushed to disk
// (fsync), renamed over the destination and the folder is synced. A reader sees the old file or the
// complete new one, never a torn one; a killed process leaves at most a ".tmp" file behind.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace ivorybill {

class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path destination);
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();  // without commit(): the temporary file is removed, the destination untouched

  void write(const void* data, std::size_t bytes);
  void write(std::string_view text) { write(text.data(), text.size()); }
  void commit();  // fsync, rename onto the destination, fsync the folder; throws IOError

  const std::filesystem::path& destination() const { return destination_; }

 private:
  std::filesystem::path destination_;
  std::filesystem::path temporary_;
  int fd_ = -1;
};

// Writes a whole file atomically.
void write_file_atomic(const std::filesystem::path& destination, std::string_view contents);

// Reads a whole file; throws IOError naming the path.
std::string read_file(const std::filesystem::path& path);

}  // namespace ivorybill
