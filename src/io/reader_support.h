// Plumbing shared by the file readers (NRRD, MetaImage, NIfTI, raw, VTI): streamed, chunked conversion of
// stored voxels into the int16 HU result so that the peak memory of a read stays near the size of the
// result; file-size checks that name expected and actual byte counts; the ReadOptions every reader applies.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/progress.h"
#include "io/volume_reader.h"
#include "io/voxel_conversion.h"

namespace ivorybill::io {

// Stored bytes read (or inflated) per step. Small next to a CT volume, large enough that the per-call
// overhead of file reads and progress reports does not show.
constexpr std::size_t read_chunk_bytes = 16u << 20;

// Collects stored bytes in pieces of any size, regroups them into whole voxels and hands each run of whole
// voxels to `convert(src, count, first_voxel_index)`. Reports progress as "read <file name>".
class VoxelSink {
 public:
  using Convert = std::function<void(const unsigned char* src, std::size_t count, std::size_t first_index)>;
  VoxelSink(std::uint64_t voxel_count, int bytes_per_voxel, Convert convert, ProgressCallback progress,
            const std::filesystem::path& file);

  // The next `bytes` bytes passed to consume() are discarded (NRRD "byte skip" inside compressed data).
  void skip(std::uint64_t bytes) { skip_ += bytes; }
  void consume(const unsigned char* data, std::size_t bytes);
  std::uint64_t stored_bytes() const { return voxel_count_ * static_cast<std::uint64_t>(bpv_); }
  bool complete() const { return done_ == voxel_count_; }

 private:
  std::uint64_t voxel_count_;
  int bpv_;
  Convert convert_;
  ProgressCallback progress_;
  std::string task_;
  std::uint64_t done_ = 0;  // voxels converted
  std::uint64_t skip_ = 0;
  unsigned char partial_[8]{};
  int partial_bytes_ = 0;
  double last_report_ = -1.0;
};

// A Convert that writes HU (slope * stored + intercept) into `volume`, which must already be sized.
VoxelSink::Convert hu_converter(Volume& volume, ScalarType type, bool swap_bytes, double slope, double intercept,
                                const std::filesystem::path& file);
// A Convert that copies uint8 labels into `labels`, which must already be sized.
VoxelSink::Convert label_copier(LabelMap& labels);

// Opens a file for binary reading; IOError naming the path when it cannot.
std::ifstream open_binary(const std::filesystem::path& file);
// Size in bytes; IOError when the file does not exist or is not a regular file.
std::uint64_t file_size_of(const std::filesystem::path& file);

// Reads exactly `bytes` from `in` (positioned at the data) into `sink`, in chunks. A short file is an
// InvalidInputError naming the file, the data offset, the expected and the actual byte counts.
void read_raw_into(std::istream& in, std::uint64_t bytes, VoxelSink& sink, const std::filesystem::path& file,
                   std::uint64_t data_offset);

// Compares the bytes a data file holds after `data_offset` with the `expected` bytes a header declares.
// Shorter: InvalidInputError "truncated". Longer by at least one slice (`slice_bytes`): InvalidInputError,
// because a whole extra slice means the header describes other data than the file holds (wrong sizes or
// type), and reading on would give a plausible but wrong volume. Longer by less: a warning (padding or
// trailing metadata some scanners add), the extra bytes are ignored.
void check_raw_data_size(const std::filesystem::path& file, std::uint64_t file_bytes, std::uint64_t data_offset,
                         std::uint64_t expected, std::uint64_t slice_bytes, const std::string& field,
                         std::vector<std::string>& warnings);

// The data file a detached header names (NRRD "data file", MetaImage ElementDataFile): `value` taken
// relative to the header's folder unless absolute. Unless `allow_outside` (ReadOptions::
// allow_data_outside_header_folder), the file, with symlinks followed, must lie in the header's folder or
// below it: a header is often downloaded or shared on its own, and one that names ../x or /etc/passwd
// would make a read of it read (and report on) a file the user never named. InvalidInputError naming
// the header, the field, the value and the folder otherwise.
std::filesystem::path detached_data_file(const std::filesystem::path& header_file, const std::string& value,
                                         const std::string& field, bool allow_outside);

// Peak bytes of a streamed read: the int16 result, one chunk of stored voxels and, for compressed data,
// zlib's input and output buffers.
std::uint64_t streamed_read_peak_bytes(std::uint64_t voxel_count, int stored_bytes_per_voxel, bool compressed);

// Applies ReadOptions::spacing to `geometry` (mm) when set.
void apply_spacing_option(ImageGeometry& geometry, const ReadOptions& options);
// The slope and intercept to apply: the options' values when set, else the file's; then, with
// ReadOptions::keep_stored_values, those of keep_stored_values_if_asked.
void apply_rescale_options(VolumeHeader& header, const ReadOptions& options);
// With ReadOptions::keep_stored_values: slope 1 and the stored type's offset (stored_value_offset), for
// readers that set the file's own rescale after apply_rescale_options. Idempotent.
void keep_stored_values_if_asked(VolumeHeader& header, const ReadOptions& options);
// The offset that puts every value of `scalar_type` (VolumeHeader::scalar_type) into int16 exactly:
// −32768 for uint16, 0 for int8, uint8 and int16. ConfigError naming `file` for wider types.
int stored_value_offset(const std::string& scalar_type, const std::filesystem::path& file);

// The memory check every reader makes before allocating: dims against overflow, then the peak estimate
// against ReadOptions::memory_limit_bytes (0: the memory available now).
void check_read_memory(const VolumeHeader& header, const ReadOptions& options);

// Allocates the result volume for `header` (HU, int16).
Volume allocate_volume(const ImageGeometry& geometry);

// "read scan.nrrd": the progress task of a read.
std::string read_task(const std::filesystem::path& file);

// Reads one header line (without its "\n" or "\r\n") of at most `max_bytes`; false at end of file.
// A longer line is an InvalidInputError naming the file: binary data where a text header was expected.
bool read_header_line(std::istream& in, std::string& line, const std::filesystem::path& file,
                      std::size_t max_bytes = 1u << 16);

// Parses numbers, with messages naming the file, the field and the value.
double parse_double(const std::string& text, const std::filesystem::path& file, const std::string& field);
std::int64_t parse_int(const std::string& text, const std::filesystem::path& file, const std::string& field);
// Whitespace-separated numbers; exactly `count` of them.
std::vector<double> parse_doubles(const std::string& text, std::size_t count, const std::filesystem::path& file,
                                  const std::string& field);

// Lower-case copy, and whitespace-trimmed copy.
std::string to_lower(std::string text);
std::string trim(const std::string& text);
// True when `path` ends with `suffix`, case-insensitively (".nii.gz").
bool has_suffix(const std::filesystem::path& path, const std::string& suffix);

}  // namespace ivorybill::io
