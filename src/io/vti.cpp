#include "io/vti.h"

#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <regex>

#include <fmt/format.h>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkExecutive.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkType.h>
#include <vtkXMLImageDataReader.h>

#include "core/error.h"
#include "io/reader_support.h"
#include "io/string_checked_xml_reader.h"
#include "io/vtk_xml_io.h"

namespace ivorybill::io {
namespace {

constexpr std::size_t max_header_bytes = 1u << 20;

using Attributes = std::map<std::string, std::string>;

// The attributes of the first start tag `<name ...>` at or after `from`; npos when absent.
std::size_t find_tag(const std::string& xml, const std::string& name, std::size_t from, Attributes& attributes,
                     std::size_t* tag_end = nullptr) {
  std::size_t pos = from;
  while ((pos = xml.find("<" + name, pos)) != std::string::npos) {
    char next = pos + name.size() + 1 < xml.size() ? xml[pos + name.size() + 1] : '\0';
    if (next == ' ' || next == '>' || next == '\t' || next == '\n' || next == '\r' || next == '/') break;
    pos += 1;
  }
  if (pos == std::string::npos) return pos;
  std::size_t end = xml.find('>', pos);
  if (end == std::string::npos) return std::string::npos;
  static const std::regex attribute(R"(([A-Za-z_][A-Za-z0-9_]*)\s*=\s*\"([^\"]*)\")");
  attributes.clear();
  std::string tag = xml.substr(pos, end - pos);
  for (auto it = std::sregex_iterator(tag.begin(), tag.end(), attribute); it != std::sregex_iterator(); ++it)
    attributes[(*it)[1].str()] = (*it)[2].str();
  if (tag_end) *tag_end = end + 1;
  return pos;
}

bool vtk_type_to_scalar(const std::string& name, ScalarType& type) {
  static const std::map<std::string, ScalarType> names = {
      {"Int8", ScalarType::int8},       {"UInt8", ScalarType::uint8},    {"Int16", ScalarType::int16},
      {"UInt16", ScalarType::uint16},   {"Int32", ScalarType::int32},    {"UInt32", ScalarType::uint32},
      {"Float32", ScalarType::float32}, {"Float64", ScalarType::float64}};
  auto it = names.find(name);
  if (it == names.end()) return false;
  type = it->second;
  return true;
}

bool vtk_data_type_to_scalar(int vtk_type, ScalarType& type) {
  switch (vtk_type) {
    case VTK_SIGNED_CHAR:
    case VTK_CHAR:
      type = ScalarType::int8;
      return true;
    case VTK_UNSIGNED_CHAR:
      type = ScalarType::uint8;
      return true;
    case VTK_SHORT:
      type = ScalarType::int16;
      return true;
    case VTK_UNSIGNED_SHORT:
      type = ScalarType::uint16;
      return true;
    case VTK_INT:
      type = ScalarType::int32;
      return true;
    case VTK_UNSIGNED_INT:
      type = ScalarType::uint32;
      return true;
    case VTK_FLOAT:
      type = ScalarType::float32;
      return true;
    case VTK_DOUBLE:
      type = ScalarType::float64;
      return true;
  }
  return false;
}

// Collects what VTK would print to the console (errors from objects without an ErrorEvent observer, such
// as the XML parser) while a read runs, so they end up in our exception instead.
class CapturingOutputWindow : public vtkOutputWindow {
 public:
  static CapturingOutputWindow* New();
  vtkTypeMacro(CapturingOutputWindow, vtkOutputWindow);
  void DisplayText(const char* text) override { add(text); }
  void DisplayErrorText(const char* text) override { add(text); }
  void DisplayWarningText(const char* text) override { add(text); }
  void DisplayGenericWarningText(const char* text) override { add(text); }
  void DisplayDebugText(const char*) override {}
  std::vector<std::string> messages;

 private:
  void add(const char* text) {
    if (text) messages.push_back(trim(text));
  }
};
vtkStandardNewMacro(CapturingOutputWindow);

// Installs the capturing window for one scope; VTK's output window is process-global, so reads that go
// through VTK are serialised.
class ScopedOutputCapture {
 public:
  ScopedOutputCapture() : lock_(mutex()) {
    previous_ = vtkOutputWindow::GetInstance();
    window_ = vtkSmartPointer<CapturingOutputWindow>::New();
    vtkOutputWindow::SetInstance(window_);
  }
  ~ScopedOutputCapture() { vtkOutputWindow::SetInstance(previous_); }
  const std::vector<std::string>& messages() const { return window_->messages; }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  vtkSmartPointer<vtkOutputWindow> previous_;
  vtkSmartPointer<CapturingOutputWindow> window_;
};

struct ReaderEvents {
  std::vector<std::string> errors;
  std::vector<std::string> warnings;
  ProgressCallback progress;
  std::string task;
  bool cancelled = false;
  vtkAlgorithm* reader = nullptr;
};

void on_reader_event(vtkObject*, unsigned long event, void* client, void* call_data) {
  auto* ev = static_cast<ReaderEvents*>(client);
  if (event == vtkCommand::ErrorEvent || event == vtkCommand::WarningEvent) {
    auto& list = event == vtkCommand::ErrorEvent ? ev->errors : ev->warnings;
    if (call_data) list.push_back(trim(static_cast<const char*>(call_data)));
    return;
  }
  if (event == vtkCommand::ProgressEvent && ev->progress && call_data && !ev->cancelled) {
    // No exception may cross VTK's frames: ask the reader to abort and throw after Update() returns.
    double f = *static_cast<double*>(call_data);
    if (!ev->progress(ev->task, 0.8 * f)) {
      ev->cancelled = true;
      ev->reader->AbortExecuteOn();
    }
  }
}

}  // namespace

VtiHeader parse_vti_header(const std::filesystem::path& file) {
  VtiHeader h;
  h.file = file;
  const std::uint64_t size = file_size_of(file);
  if (size == 0)
    throw InvalidInputError(
        fmt::format("{}: file is empty (0 bytes); a .vti file is VTK XML starting with <VTKFile", file.string()));
  std::ifstream in = open_binary(file);
  std::string xml(static_cast<std::size_t>(std::min<std::uint64_t>(size, max_header_bytes)), '\0');
  in.read(xml.data(), static_cast<std::streamsize>(xml.size()));
  xml.resize(static_cast<std::size_t>(in.gcount()));
  // Everything after the appended-data marker is binary; tags must be searched before it only.
  std::size_t appended = xml.find("<AppendedData");
  const std::string head = appended == std::string::npos ? xml : xml.substr(0, appended);

  Attributes a;
  if (find_tag(head, "VTKFile", 0, a) == std::string::npos) {
    std::string start = xml.substr(0, std::min<std::size_t>(xml.size(), 20));
    for (char& c : start)
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '.';
    throw InvalidInputError(
        fmt::format("{}: wrong magic: no <VTKFile> element (the file starts with \"{}\"); this is not "
                    "a VTK XML file",
                    file.string(), start));
  }
  if (a["type"] != "ImageData")
    throw InvalidInputError(
        fmt::format("{}: VTKFile type is \"{}\"; a .vti file holds ImageData", file.string(), a["type"]));
  h.big_endian = a["byte_order"] == "BigEndian";
  const std::string header_type = a.count("header_type") ? a["header_type"] : "UInt32";
  if (header_type != "UInt32" && header_type != "UInt64")
    throw InvalidInputError(
        fmt::format("{}: header_type is \"{}\"; it must be UInt32 or UInt64", file.string(), header_type));
  h.compressed = a.count("compressor") && !a["compressor"].empty();

  if (find_tag(head, "ImageData", 0, a) == std::string::npos)
    throw InvalidInputError(
        fmt::format("{}: no <ImageData> element in the XML header (truncated file?)", file.string()));
  if (!a.count("WholeExtent"))
    throw InvalidInputError(fmt::format("{}: <ImageData> has no WholeExtent attribute", file.string()));
  auto extent = parse_doubles(a["WholeExtent"], 6, file, "WholeExtent");
  for (int n = 0; n < 6; ++n) {
    if (extent[n] != std::floor(extent[n]) || std::abs(extent[n]) > 4e18)
      throw InvalidInputError(
          fmt::format("{}: WholeExtent is \"{}\"; it must be six integers", file.string(), a["WholeExtent"]));
    h.whole_extent[n] = static_cast<std::int64_t>(extent[n]);
  }
  for (int axis = 0; axis < 3; ++axis)
    h.geometry.dims[axis] = h.whole_extent[2 * axis + 1] - h.whole_extent[2 * axis] + 1;
  if (a.count("Spacing")) {
    auto s = parse_doubles(a["Spacing"], 3, file, "Spacing");
    h.geometry.spacing = {s[0], s[1], s[2]};
  }
  glm::dvec3 origin(0.0);
  if (a.count("Origin")) {
    auto o = parse_doubles(a["Origin"], 3, file, "Origin");
    origin = {o[0], o[1], o[2]};
  }
  if (a.count("Direction")) {
    auto d = parse_doubles(a["Direction"], 9, file, "Direction");
    for (int axis = 0; axis < 3; ++axis) h.geometry.direction[axis] = glm::dvec3(d[axis], d[3 + axis], d[6 + axis]);
  }
  const glm::dvec3 first_index(static_cast<double>(h.whole_extent[0]), static_cast<double>(h.whole_extent[2]),
                               static_cast<double>(h.whole_extent[4]));
  h.geometry.origin = origin + h.geometry.direction * (h.geometry.spacing * first_index);

  std::size_t point_data_end = 0;
  std::size_t pd = find_tag(head, "PointData", 0, a, &point_data_end);
  if (pd == std::string::npos)
    throw InvalidInputError(
        fmt::format("{}: the image has no <PointData> (voxel values); cell data is not a CT volume", file.string()));
  const std::string wanted = a.count("Scalars") ? a["Scalars"] : "";
  const std::size_t pd_close = head.find("</PointData", point_data_end);
  std::size_t pos = point_data_end;
  bool found = false;
  while (true) {
    std::size_t tag_end = 0;
    std::size_t at = find_tag(head, "DataArray", pos, a, &tag_end);
    if (at == std::string::npos || (pd_close != std::string::npos && at > pd_close)) break;
    if (wanted.empty() || a["Name"] == wanted) {
      found = true;
      break;
    }
    pos = tag_end;
  }
  if (!found)
    throw InvalidInputError(fmt::format("{}: no point-data DataArray{} in the XML header", file.string(),
                                        wanted.empty() ? "" : " named \"" + wanted + "\""));
  h.array_name = a["Name"];
  h.vtk_type = a["type"];
  h.format = a["format"];
  if (!vtk_type_to_scalar(h.vtk_type, h.type))
    throw InvalidInputError(
        fmt::format("{}: DataArray \"{}\" has type \"{}\"; supported types are Int8, UInt8, Int16, "
                    "UInt16, Int32, UInt32, Float32 and Float64",
                    file.string(), h.array_name, h.vtk_type));
  if (a.count("NumberOfComponents") && a["NumberOfComponents"] != "1")
    throw InvalidInputError(fmt::format("{}: DataArray \"{}\" has NumberOfComponents {}; a CT volume has one",
                                        file.string(), h.array_name, a["NumberOfComponents"]));
  checked_voxel_bytes(file, "WholeExtent", h.geometry.dims, bytes_per_voxel(h.type));
  check_geometry(file, h.geometry);

  // Uncompressed raw appended data: the array's bytes must lie inside the file.
  if (h.format == "appended" && !h.compressed && appended != std::string::npos) {
    Attributes ad;
    std::size_t ad_end = 0;
    find_tag(xml, "AppendedData", appended, ad, &ad_end);
    std::size_t underscore = xml.find('_', ad_end);
    if (ad["encoding"] == "raw" && underscore != std::string::npos) {
      const std::uint64_t offset =
          a.count("offset") ? static_cast<std::uint64_t>(parse_int(a["offset"], file, "offset")) : 0;
      const std::uint64_t header_bytes = header_type == "UInt64" ? 8 : 4;
      const std::uint64_t stored = static_cast<std::uint64_t>(h.geometry.voxel_count()) * bytes_per_voxel(h.type);
      const std::uint64_t needed = underscore + 1 + offset + header_bytes + stored;
      if (size < needed)
        throw InvalidInputError(
            fmt::format("{}: file is truncated: WholeExtent and type {} declare {} bytes of voxel data "
                        "ending at byte {} but the file has {} bytes",
                        file.string(), h.vtk_type, stored, needed, size));
    }
  }
  return h;
}

namespace {

VolumeHeader to_volume_header(const VtiHeader& h, const ReadOptions& options) {
  VolumeHeader v;
  v.path = h.file;
  v.format = VolumeFormat::vti;
  v.geometry = h.geometry;
  apply_spacing_option(v.geometry, options);
  v.scalar_type = to_string(h.type);
  v.bytes_per_voxel = bytes_per_voxel(h.type);
  v.compressed = h.compressed;
  v.file_bytes = file_size_of(h.file);
  v.files = {h.file};
  apply_rescale_options(v, options);
  v.description = fmt::format("VTK ImageData {} \"{}\" {}×{}×{}{}", h.vtk_type, h.array_name, h.geometry.dims[0],
                              h.geometry.dims[1], h.geometry.dims[2], h.compressed ? " compressed" : "");
  return v;
}

// VTK messages start with "ERROR: In <source file>, line N" and span lines; keep the text after it.
std::string clean_vtk_message(std::string m) {
  if (m.rfind("ERROR: In ", 0) == 0 || m.rfind("Warning: In ", 0) == 0) {
    std::size_t nl = m.find('\n');
    m = nl == std::string::npos ? m : m.substr(nl + 1);
  }
  for (char& c : m)
    if (c == '\n' || c == '\r') c = ' ';
  return trim(m);
}

std::string join_messages(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::string out;
  for (const auto* list : {&a, &b})
    for (const auto& raw : *list) {
      const std::string m = clean_vtk_message(raw);
      if (m.empty() || out.find(m) != std::string::npos) continue;
      if (!out.empty()) out += "; ";
      out += m.size() > 300 ? m.substr(0, 300) + "..." : m;
    }
  return out;
}

}  // namespace

std::uint64_t vti_read_peak_bytes(const VolumeHeader& header) {
  const std::uint64_t n = static_cast<std::uint64_t>(header.geometry.voxel_count());
  // VTK decompresses block by block, but the whole compressed payload may be buffered with the XML.
  return n * 2 + n * static_cast<std::uint64_t>(header.bytes_per_voxel) + (header.compressed ? header.file_bytes : 0);
}

VolumeHeader read_vti_header(const std::filesystem::path& file, const ReadOptions& options) {
  return to_volume_header(parse_vti_header(file), options);
}

ReadResult read_vti(const std::filesystem::path& file, const ReadOptions& options, const ProgressCallback& progress) {
  VtiHeader h = parse_vti_header(file);
  detail::check_vtk_xml_array_types(file);
  ReadResult result;
  result.header = to_volume_header(h, options);
  check_geometry(file, result.header.geometry);
  check_memory_for(file, vti_read_peak_bytes(result.header), options.memory_limit_bytes);

  ReaderEvents events;
  events.progress = progress;
  events.task = read_task(file);
  vtkSmartPointer<vtkImageData> image;
  {
    ScopedOutputCapture capture;
    vtkNew<detail::StringCheckedXmlReader<vtkXMLImageDataReader>> reader;
    events.reader = reader;
    vtkNew<vtkCallbackCommand> callback;
    callback->SetCallback(on_reader_event);
    callback->SetClientData(&events);
    reader->AddObserver(vtkCommand::ErrorEvent, callback);
    reader->AddObserver(vtkCommand::WarningEvent, callback);
    reader->AddObserver(vtkCommand::ProgressEvent, callback);
    // The XML parser and the pipeline executive report their own errors; without observers those go to
    // the console (vtkLogger) instead of into our message.
    reader->SetParserErrorObserver(callback);
    reader->SetReaderErrorObserver(callback);
    reader->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, callback);
    reader->SetFileName(file.c_str());
    reader->Update();
    if (events.cancelled) throw CancelledError("cancelled during " + events.task);
    image = reader->GetOutput();
    const std::string messages = join_messages(events.errors, capture.messages());
    if (reader->GetErrorCode() != 0 || !events.errors.empty() || !image)
      throw InvalidInputError(fmt::format("{}: VTK could not read the image data: {}", file.string(),
                                          messages.empty() ? "unknown error" : messages));
    if (!capture.messages().empty() || !events.warnings.empty())
      result.warnings.push_back(
          fmt::format("{}: VTK: {}", file.string(), join_messages(events.warnings, capture.messages())));
  }
  int dims[3];
  image->GetDimensions(dims);
  if (dims[0] != h.geometry.dims[0] || dims[1] != h.geometry.dims[1] || dims[2] != h.geometry.dims[2])
    throw InvalidInputError(fmt::format("{}: VTK read {}×{}×{} voxels but WholeExtent declares {}×{}×{}", file.string(),
                                        dims[0], dims[1], dims[2], h.geometry.dims[0], h.geometry.dims[1],
                                        h.geometry.dims[2]));
  vtkDataArray* array = image->GetPointData()->GetArray(h.array_name.c_str());
  if (!array) array = image->GetPointData()->GetScalars();
  if (!array || array->GetNumberOfComponents() != 1 ||
      array->GetNumberOfTuples() != static_cast<vtkIdType>(h.geometry.voxel_count()))
    throw InvalidInputError(
        fmt::format("{}: VTK read no complete single-component array \"{}\" of {} voxels (file truncated "
                    "or corrupt?)",
                    file.string(), h.array_name, h.geometry.voxel_count()));
  ScalarType type;
  if (!vtk_data_type_to_scalar(array->GetDataType(), type))
    throw InvalidInputError(fmt::format("{}: VTK returned array type {}, which ivorybill cannot convert", file.string(),
                                        array->GetDataTypeAsString()));

  result.volume = allocate_volume(result.header.geometry);
  const auto* src = static_cast<const unsigned char*>(array->GetVoidPointer(0));
  const std::size_t count = static_cast<std::size_t>(h.geometry.voxel_count());
  const int bpv = bytes_per_voxel(type);
  const std::size_t step = std::max<std::size_t>(1, read_chunk_bytes / static_cast<std::size_t>(bpv));
  for (std::size_t first = 0; first < count; first += step) {
    std::size_t n = std::min(step, count - first);
    // VTK has already swapped big-endian data to host order.
    convert_to_hu(src + first * bpv, type, false, n, result.header.rescale_slope, result.header.rescale_intercept,
                  result.volume.voxels.data() + first, file, first);
    report_progress(progress, events.task, 0.8 + 0.2 * static_cast<double>(first + n) / static_cast<double>(count));
  }
  return result;
}

}  // namespace ivorybill::io
