// A read-only view of a byte range of a file, mapped rather than copied: whole-buffer decompression of a
// CT volume reads its compressed bytes once, straight from the page cache, without a second copy in memory.
// The file must not shrink while it is mapped (another process truncating it would fault the read); the
// readers map only for the one call that inflates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace ivorybill::io {

class MappedFileRange {
 public:
  // Maps bytes [offset, offset + length) of `file`. IOError naming the file when it cannot be opened or
  // mapped; InvalidInputError when the range runs past the end of the file.
  MappedFileRange(const std::filesystem::path& file, std::uint64_t offset, std::uint64_t length);
  MappedFileRange(const MappedFileRange&) = delete;
  MappedFileRange& operator=(const MappedFileRange&) = delete;
  ~MappedFileRange();

  const unsigned char* data() const { return data_; }
  std::size_t size() const { return length_; }

 private:
  void* mapping_ = nullptr;  // page-aligned start of the mapping
  std::size_t mapping_bytes_ = 0;
  const unsigned char* data_ = nullptr;
  std::size_t length_ = 0;
};

}  // namespace ivorybill::io
