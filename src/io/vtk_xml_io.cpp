#include "io/vtk_xml_io.h"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string_view>

#include <fmt/format.h>
#include <vtkAlgorithm.h>
#include <vtkCommand.h>
#include <vtkDataObject.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkXMLWriter.h>

#include "core/error.h"

namespace ivorybill::io::detail {

namespace {

// The value of attribute `name` in the text of a start tag (between "<" and ">"), either quote.
std::optional<std::string> attribute(std::string_view tag, std::string_view name) {
  for (std::size_t pos = tag.find(name); pos != std::string_view::npos; pos = tag.find(name, pos + 1)) {
    if (pos == 0 || !std::isspace(static_cast<unsigned char>(tag[pos - 1]))) continue;
    std::size_t i = pos + name.size();
    while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
    if (i >= tag.size() || tag[i] != '=') continue;
    ++i;
    while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
    if (i >= tag.size() || (tag[i] != '"' && tag[i] != '\'')) continue;
    const std::size_t end = tag.find(tag[i], i + 1);
    if (end == std::string_view::npos) return std::string(tag.substr(i + 1));
    return std::string(tag.substr(i + 1, end - i - 1));
  }
  return std::nullopt;
}

// The type names vtkXMLDataElement::GetWordTypeAttribute accepts (VTK 9.1).
bool is_vtk_xml_type(const std::string& type) {
  static const std::array<const char*, 12> types = {"Int8",  "UInt8",  "Int16",   "UInt16",  "Int32",  "UInt32",
                                                    "Int64", "UInt64", "Float32", "Float64", "String", "Bit"};
  return std::any_of(types.begin(), types.end(), [&](const char* t) { return type == t; });
}

}  // namespace

void check_vtk_xml_array_types(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;
  // Tags are read in chunks so that a large ASCII file is not held in memory; `pending` keeps the start of a
  // tag cut by a chunk's end.
  constexpr std::size_t chunk_bytes = 1u << 16, max_tag_bytes = 1u << 20;
  std::string pending;
  std::uint64_t pending_offset = 0;  // file offset of pending[0]
  std::vector<char> chunk(chunk_bytes);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    pending.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
    std::size_t pos = 0;
    while (true) {
      const std::size_t lt = pending.find('<', pos);
      if (lt == std::string::npos) {
        pos = pending.size();
        break;
      }
      const std::size_t gt = pending.find('>', lt);
      if (gt == std::string::npos) {
        pos = pending.size() - lt > max_tag_bytes ? pending.size() : lt;  // an endless "tag" is VTK's to refuse
        break;
      }
      const std::string_view tag(pending.data() + lt + 1, gt - lt - 1);
      const std::size_t name_end = tag.find_first_of(" \t\r\n/");
      const std::string_view element = tag.substr(0, name_end);
      if (element == "AppendedData") return;  // raw binary from here on
      if (element == "DataArray" || element == "Array") {
        const std::optional<std::string> type = attribute(tag, "type");
        if (!type || !is_vtk_xml_type(*type))
          throw InvalidInputError(fmt::format(
              "{}: the <{}> at byte {} has {}; VTK XML types are Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, "
              "UInt64, Float32, Float64, String and Bit",
              path.string(), element, pending_offset + lt, type ? fmt::format("type=\"{}\"", *type) : "no type"));
      }
      pos = gt + 1;
    }
    pending.erase(0, pos);
    pending_offset += pos;
  }
}

VtkMessages::VtkMessages(vtkAlgorithm* algorithm) {
  callback->SetClientData(this);
  callback->SetCallback([](vtkObject*, unsigned long event, void* client, void* data) {
    if (event != vtkCommand::ErrorEvent) return;
    // "ERROR: In file, line N\nvtkClass (0x...): what went wrong\n" and, from the executive, the whole
    // pipeline request after it: keep the first two lines.
    std::string text = data ? static_cast<const char*>(data) : "unknown error";
    const std::size_t first = text.find('\n');
    const std::size_t second = first == std::string::npos ? first : text.find('\n', first + 1);
    text = text.substr(0, second);
    std::replace(text.begin(), text.end(), '\n', ' ');
    static_cast<VtkMessages*>(client)->errors.push_back(text);
  });
  algorithm->AddObserver(vtkCommand::ErrorEvent, callback);
  algorithm->AddObserver(vtkCommand::WarningEvent, callback);
  algorithm->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, callback);
}

std::string VtkMessages::joined() const {
  std::string s;
  for (const auto& e : errors) s += (s.empty() ? "" : "; ") + e;
  return s.empty() ? "unknown error" : s;
}

void write_vtk_xml_atomic(const std::filesystem::path& path, vtkXMLWriter* writer, vtkDataObject* data,
                          const std::string& what) {
  std::random_device rd;
  std::filesystem::path temporary = path;
  temporary += fmt::format(".tmp-{:08x}", rd());
  VtkMessages messages(writer);
  writer->SetInputData(data);
  writer->SetFileName(temporary.c_str());
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  writer->SetCompressorTypeToZLib();
  writer->SetCompressionLevel(1);  // zlib level 1: most of the size gain at a fraction of level 5's time
  writer->SetHeaderTypeToUInt64();
  const int ok = writer->Write();
  auto fail = [&](const std::string& why) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw IOError(fmt::format("{}: {}", path.string(), why));
  };
  // VTK does not always say that the disk filled up (its pipeline reports a failed request): look.
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  struct statvfs fs {};
  const bool full =
      ::statvfs(folder.c_str(), &fs) == 0 && static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize < (1u << 20);
  const bool failed = !ok || writer->GetErrorCode() != 0 || !messages.errors.empty();
  if (failed && (writer->GetErrorCode() == vtkErrorCode::OutOfDiskSpaceError || full))
    fail("No space left on device (nothing of the file is kept)");
  if (failed) fail(fmt::format("VTK could not write {}: {}", what, messages.joined()));
  const int fd = ::open(temporary.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    if (fd >= 0) ::close(fd);
    fail(std::string("fsync failed: ") + std::strerror(errno));
  }
  ::close(fd);
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) fail("rename of the temporary file failed: " + ec.message());
  if (const int dfd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY); dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace ivorybill::io::detail
