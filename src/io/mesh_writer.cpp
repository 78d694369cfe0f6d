#include "io/mesh_writer.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkStringArray.h>
#include <vtkTypeInt32Array.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/string_checked_xml_reader.h"
#include "io/vtk_xml_io.h"

namespace ivorybill::io {
namespace {

static_assert(sizeof(glm::dvec3) == 3 * sizeof(double), "glm::dvec3 must be three packed doubles");

// The same conversion as surface/vtk_mesh.h; io does not depend on the surface target, so a private copy.
vtkSmartPointer<vtkPolyData> to_polydata(const TriMesh& mesh) {
  vtkNew<vtkDoubleArray> coordinates;
  coordinates->SetNumberOfComponents(3);
  coordinates->SetNumberOfTuples(static_cast<vtkIdType>(mesh.vertices.size()));
  std::memcpy(coordinates->GetPointer(0), mesh.vertices.data(), mesh.vertices.size() * sizeof(glm::dvec3));
  vtkNew<vtkPoints> points;
  points->SetData(coordinates);
  const auto n = static_cast<vtkIdType>(mesh.triangles.size());
  vtkNew<vtkTypeInt32Array> offsets, connectivity;
  offsets->SetNumberOfTuples(n + 1);
  for (vtkIdType i = 0; i <= n; ++i) offsets->SetValue(i, static_cast<std::int32_t>(3 * i));
  connectivity->SetNumberOfTuples(3 * n);
  std::memcpy(connectivity->GetPointer(0), mesh.triangles.data(), 3 * n * sizeof(std::int32_t));
  vtkNew<vtkCellArray> polys;
  polys->SetData(offsets, connectivity);
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->SetPoints(points);
  pd->SetPolys(polys);
  return pd;
}

TriMesh from_polydata(vtkPolyData* pd, const std::filesystem::path& file) {
  TriMesh mesh;
  if (!pd || !pd->GetPoints()) return mesh;
  const vtkIdType np = pd->GetNumberOfPoints();
  if (np > std::numeric_limits<std::int32_t>::max())
    throw InvalidInputError(fmt::format("{}: {} vertices; at most 2^31 - 1 are supported", file.string(), np));
  mesh.vertices.resize(static_cast<std::size_t>(np));
  vtkDataArray* data = pd->GetPoints()->GetData();
  for (vtkIdType i = 0; i < np; ++i) {
    double p[3];
    data->GetTuple(i, p);
    mesh.vertices[i] = {p[0], p[1], p[2]};
  }
  vtkCellArray* polys = pd->GetPolys();
  if (!polys) return mesh;
  auto it = vtk::TakeSmartPointer(polys->NewIterator());
  for (it->GoToFirstCell(); !it->IsDoneWithTraversal(); it->GoToNextCell()) {
    vtkIdType size;
    const vtkIdType* ids;
    it->GetCurrentCell(size, ids);
    for (vtkIdType k = 0; k < size; ++k)
      if (ids[k] < 0 || ids[k] >= np)
        throw InvalidInputError(fmt::format("{}: a polygon refers to vertex {} of {}", file.string(), ids[k], np));
    for (vtkIdType k = 1; k + 1 < size; ++k)
      mesh.triangles.push_back({static_cast<std::int32_t>(ids[0]), static_cast<std::int32_t>(ids[k]),
                                static_cast<std::int32_t>(ids[k + 1])});
  }
  return mesh;
}

void check_mesh(const std::filesystem::path& path, const TriMesh& mesh) {
  if (mesh.empty())
    throw InvalidInputError(fmt::format("{}: refusing to write an empty mesh (no triangles)", path.string()));
  if (const std::string problem = vertex_index_problem(mesh); !problem.empty())
    throw InvalidInputError(fmt::format("{}: {}", path.string(), problem));
}

// Buffered output through AtomicFileWriter: one write per few MB instead of one per number.
class Buffered {
 public:
  explicit Buffered(AtomicFileWriter& out) : out_(out) { buffer_.reserve(capacity); }
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const char*>(p);
    buffer_.insert(buffer_.end(), c, c + n);
    if (buffer_.size() >= capacity) flush();
  }
  template <class T>
  void value(const T& v) {
    raw(&v, sizeof(T));
  }
  std::string& text() { return text_; }
  void flush_text() {
    raw(text_.data(), text_.size());
    text_.clear();
  }
  void flush() {
    out_.write(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

 private:
  static constexpr std::size_t capacity = 4u << 20;
  AtomicFileWriter& out_;
  std::vector<char> buffer_;
  std::string text_;
};

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  return s;
}

void write_stl(const std::filesystem::path& path, const TriMesh& mesh, const MeshMetadata& metadata) {
  AtomicFileWriter file(path);
  Buffered out(file);
  // The header must not begin with "solid", or readers take the file for ASCII STL.
  std::string header = "ivorybill binary STL";
  for (const auto& [k, v] : metadata) header += "; " + one_line(k) + "=" + one_line(v);
  header.resize(80, ' ');
  out.raw(header.data(), 80);
  out.value(static_cast<std::uint32_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const glm::dvec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    glm::dvec3 n = glm::cross(b - a, c - a);
    const double len = glm::length(n);
    n = len > 0.0 ? n / len : glm::dvec3(0.0);
    float record[12] = {float(n.x), float(n.y), float(n.z), float(a.x), float(a.y), float(a.z),
                        float(b.x), float(b.y), float(b.z), float(c.x), float(c.y), float(c.z)};
    out.raw(record, sizeof(record));
    out.value(std::uint16_t{0});
  }
  out.flush();
  file.commit();
}

void write_ply(const std::filesystem::path& path, const TriMesh& mesh, const MeshMetadata& metadata) {
  AtomicFileWriter file(path);
  Buffered out(file);
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by ivorybill\n";
  for (const auto& [k, v] : metadata) header += "comment " + one_line(k) + "=" + one_line(v) + "\n";
  header += fmt::format(
      "element vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\n"
      "property list uchar int vertex_indices\nend_header\n",
      mesh.vertices.size(), mesh.triangles.size());
  out.raw(header.data(), header.size());
  out.raw(mesh.vertices.data(), mesh.vertices.size() * sizeof(glm::dvec3));  // x86-64: little endian already
  for (const auto& t : mesh.triangles) {
    out.value(std::uint8_t{3});
    out.raw(t.data(), 3 * sizeof(std::int32_t));
  }
  out.flush();
  file.commit();
}

void write_obj(const std::filesystem::path& path, const TriMesh& mesh, const MeshMetadata& metadata) {
  AtomicFileWriter file(path);
  Buffered out(file);
  std::string& s = out.text();
  s = "# written by ivorybill\n";
  for (const auto& [k, v] : metadata) s += "# " + one_line(k) + "=" + one_line(v) + "\n";
  // fmt's "{}" prints the shortest decimal that reads back to the same double: exact and compact.
  for (const auto& p : mesh.vertices) {
    fmt::format_to(std::back_inserter(s), "v {} {} {}\n", p.x, p.y, p.z);
    if (s.size() > (1u << 20)) out.flush_text();
  }
  for (const auto& t : mesh.triangles) {
    fmt::format_to(std::back_inserter(s), "f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    if (s.size() > (1u << 20)) out.flush_text();
  }
  out.flush_text();
  out.flush();
  file.commit();
}

void write_off(const std::filesystem::path& path, const TriMesh& mesh, const MeshMetadata& metadata) {
  AtomicFileWriter file(path);
  Buffered out(file);
  std::string& s = out.text();
  // TetGen 1.5's OFF reader fails on comment lines before the data, so the metadata goes at the end.
  s = "OFF\n";
  fmt::format_to(std::back_inserter(s), "{} {} 0\n", mesh.vertices.size(), mesh.triangles.size());
  for (const auto& p : mesh.vertices) {
    fmt::format_to(std::back_inserter(s), "{} {} {}\n", p.x, p.y, p.z);
    if (s.size() > (1u << 20)) out.flush_text();
  }
  for (const auto& t : mesh.triangles) {
    fmt::format_to(std::back_inserter(s), "3 {} {} {}\n", t[0], t[1], t[2]);
    if (s.size() > (1u << 20)) out.flush_text();
  }
  s += "# written by ivorybill\n";
  for (const auto& [k, v] : metadata) s += "# " + one_line(k) + "=" + one_line(v) + "\n";
  out.flush_text();
  out.flush();
  file.commit();
}

// OFF text: "OFF", then counts "V F E", V positions, F polygons "n i0 i1 ..." (0-based); "#" comments.
TriMesh read_off(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  auto next_line = [&]() -> bool {
    while (std::getline(in, line)) {
      const auto hash = line.find('#');
      if (hash != std::string::npos) line.erase(hash);
      if (line.find_first_not_of(" \t\r") != std::string::npos) return true;
    }
    return false;
  };
  auto bad = [&](const std::string& what) {
    return InvalidInputError(fmt::format("{}: not a valid OFF file: {}", path.string(), what));
  };
  if (!next_line() || line.substr(line.find_first_not_of(" \t"), 3) != "OFF") throw bad("first line is not \"OFF\"");
  {
    const auto rest = line.substr(line.find("OFF") + 3);
    if (rest.find_first_not_of(" \t\r") == std::string::npos && !next_line()) throw bad("no counts line");
    if (rest.find_first_not_of(" \t\r") != std::string::npos) line = rest;
  }
  long long nv = -1, nf = -1;
  {
    std::istringstream counts(line);
    if (!(counts >> nv >> nf) || nv < 0 || nf < 0) throw bad("counts line \"" + line + "\"");
  }
  TriMesh mesh;
  mesh.vertices.reserve(static_cast<std::size_t>(nv));
  for (long long i = 0; i < nv; ++i) {
    double x, y, z;
    if (!next_line()) throw bad(fmt::format("{} of {} vertices", i, nv));
    std::istringstream v(line);
    if (!(v >> x >> y >> z)) throw bad(fmt::format("vertex {}: \"{}\"", i, line));
    mesh.vertices.emplace_back(x, y, z);
  }
  for (long long f = 0; f < nf; ++f) {
    if (!next_line()) throw bad(fmt::format("{} of {} faces", f, nf));
    std::istringstream p(line);
    long long n = 0;
    std::vector<long long> idx;
    if (!(p >> n) || n < 3) throw bad(fmt::format("face {}: \"{}\"", f, line));
    for (long long k = 0, i = 0; k < n; ++k) {
      if (!(p >> i) || i < 0 || i >= nv) throw bad(fmt::format("face {}: index out of range in \"{}\"", f, line));
      idx.push_back(i);
    }
    for (std::size_t k = 1; k + 1 < idx.size(); ++k)
      mesh.triangles.push_back({static_cast<std::int32_t>(idx[0]), static_cast<std::int32_t>(idx[k]),
                                static_cast<std::int32_t>(idx[k + 1])});
  }
  return mesh;
}

// Atomically, as every VTK XML file of io is written (vtk_xml_io.h).
void write_vtp(const std::filesystem::path& path, const TriMesh& mesh, const MeshMetadata& metadata,
               const VertexArrays& arrays = {}) {
  vtkSmartPointer<vtkPolyData> pd = to_polydata(mesh);
  for (const auto& [name, values] : arrays) {
    vtkNew<vtkFloatArray> a;
    a->SetName(name.c_str());
    a->SetNumberOfValues(static_cast<vtkIdType>(values.size()));
    for (std::size_t i = 0; i < values.size(); ++i) a->SetValue(static_cast<vtkIdType>(i), values[i]);
    pd->GetPointData()->AddArray(a);
  }
  for (const auto& [k, v] : metadata) {
    vtkNew<vtkStringArray> a;
    a->SetName(k.c_str());
    a->InsertNextValue(v);
    pd->GetFieldData()->AddArray(a);
  }
  vtkNew<vtkXMLPolyDataWriter> writer;
  detail::write_vtk_xml_atomic(path, writer, pd, "the PolyData");
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

MeshFormat parse_mesh_format(const std::string& name) {
  std::string n = lower(name);
  if (!n.empty() && n[0] == '.') n.erase(0, 1);
  if (n == "vtp") return MeshFormat::vtp;
  if (n == "stl") return MeshFormat::stl;
  if (n == "ply") return MeshFormat::ply;
  if (n == "obj") return MeshFormat::obj;
  if (n == "off") return MeshFormat::off;
  throw ConfigError(fmt::format("unknown mesh format \"{}\"; allowed: vtp, stl, ply, obj, off", name));
}

std::string to_string(MeshFormat format) {
  switch (format) {
    case MeshFormat::vtp:
      return "vtp";
    case MeshFormat::stl:
      return "stl";
    case MeshFormat::ply:
      return "ply";
    case MeshFormat::obj:
      return "obj";
    case MeshFormat::off:
      return "off";
  }
  return "vtp";
}

MeshFormat mesh_format_from_path(const std::filesystem::path& path) {
  try {
    return parse_mesh_format(path.extension().string());
  } catch (const ConfigError&) {
    throw InvalidInputError(fmt::format("{}: unknown mesh file extension \"{}\"; allowed: .vtp, .stl, .ply, .obj, .off",
                                        path.string(), path.extension().string()));
  }
}

void write_mesh(const std::filesystem::path& path, const TriMesh& mesh, MeshFormat format,
                const MeshMetadata& metadata) {
  check_mesh(path, mesh);
  switch (format) {
    case MeshFormat::vtp:
      return write_vtp(path, mesh, metadata);
    case MeshFormat::stl:
      if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max())
        throw InvalidInputError(
            fmt::format("{}: {} triangles exceed binary STL's 32-bit count", path.string(), mesh.triangles.size()));
      return write_stl(path, mesh, metadata);
    case MeshFormat::ply:
      return write_ply(path, mesh, metadata);
    case MeshFormat::obj:
      return write_obj(path, mesh, metadata);
    case MeshFormat::off:
      return write_off(path, mesh, metadata);
  }
}

namespace {

void add_pair(MeshMetadata& out, std::string item) {
  while (!item.empty() && (item.back() == ' ' || item.back() == '\r')) item.pop_back();
  while (!item.empty() && item.front() == ' ') item.erase(0, 1);
  const auto eq = item.find('=');
  if (eq != std::string::npos && eq > 0) out.emplace_back(item.substr(0, eq), item.substr(eq + 1));
}

// The key=value pairs of the text formats' headers (the part write_mesh writes; other files may have none).
MeshMetadata read_text_metadata(const std::filesystem::path& path, MeshFormat format) {
  MeshMetadata out;
  std::ifstream in(path, std::ios::binary);
  if (format == MeshFormat::stl) {
    std::string header(80, '\0');
    in.read(header.data(), 80);
    std::size_t start = 0;
    while (start < header.size()) {
      std::size_t end = header.find(';', start);
      if (end == std::string::npos) end = header.size();
      add_pair(out, header.substr(start, end - start));
      start = end + 1;
    }
    return out;
  }
  std::string line;
  while (std::getline(in, line)) {
    if (format == MeshFormat::ply) {
      if (line.rfind("end_header", 0) == 0) break;
      if (line.rfind("comment ", 0) == 0) add_pair(out, line.substr(8));
    } else if (format == MeshFormat::off) {  // off: comments anywhere (ivorybill writes them last)
      if (!line.empty() && line[0] == '#') add_pair(out, line.substr(1));
      continue;
    } else {  // obj: comments come first
      if (line.empty()) continue;
      if (line[0] != '#') break;
      add_pair(out, line.substr(1));
    }
  }
  return out;
}

}  // namespace

TriMesh read_mesh(const std::filesystem::path& path, MeshMetadata* metadata) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IOError(fmt::format("{}: no such mesh file", path.string()));
  const MeshFormat format = mesh_format_from_path(path);
  if (format == MeshFormat::off) {
    if (metadata) *metadata = read_text_metadata(path, format);
    return read_off(path);
  }
  if (format == MeshFormat::vtp) detail::check_vtk_xml_array_types(path);
  vtkSmartPointer<vtkAlgorithm> reader;
  switch (format) {
    case MeshFormat::vtp: {
      auto r = vtkSmartPointer<detail::StringCheckedXmlReader<vtkXMLPolyDataReader>>::New();
      r->SetFileName(path.c_str());
      reader = r;
      break;
    }
    case MeshFormat::stl: {
      auto r = vtkSmartPointer<vtkSTLReader>::New();
      r->SetFileName(path.c_str());
      r->MergingOn();
      reader = r;
      break;
    }
    case MeshFormat::ply: {
      auto r = vtkSmartPointer<vtkPLYReader>::New();
      r->SetFileName(path.c_str());
      reader = r;
      break;
    }
    case MeshFormat::obj: {
      auto r = vtkSmartPointer<vtkOBJReader>::New();
      r->SetFileName(path.c_str());
      reader = r;
      break;
    }
    case MeshFormat::off:
      break;  // parsed above
  }
  detail::VtkMessages messages(reader);
  reader->Update();
  auto* pd = vtkPolyData::SafeDownCast(reader->GetOutputDataObject(0));
  if (!messages.errors.empty() || !pd)
    throw InvalidInputError(fmt::format("{}: VTK could not read the mesh: {}", path.string(), messages.joined()));
  if (metadata) {
    metadata->clear();
    if (format == MeshFormat::vtp) {
      vtkFieldData* fd = pd->GetFieldData();
      for (int i = 0; fd && i < fd->GetNumberOfArrays(); ++i)
        if (auto* s = vtkStringArray::SafeDownCast(fd->GetAbstractArray(i));
            s && s->GetNumberOfValues() > 0 && s->GetName())
          metadata->emplace_back(s->GetName(), s->GetValue(0));
    } else {
      *metadata = read_text_metadata(path, format);
    }
  }
  return from_polydata(pd, path);
}

void write_vtp_with_arrays(const std::filesystem::path& path, const TriMesh& mesh, const VertexArrays& arrays,
                           const MeshMetadata& metadata) {
  check_mesh(path, mesh);
  std::vector<std::string> seen;
  for (const auto& [name, values] : arrays) {
    if (name.empty() || std::find(seen.begin(), seen.end(), name) != seen.end())
      throw InvalidInputError(fmt::format("{}: vertex array name \"{}\" is empty or repeated", path.string(), name));
    if (values.size() != mesh.vertices.size())
      throw InvalidInputError(fmt::format("{}: vertex array \"{}\" has {} values for {} vertices", path.string(), name,
                                          values.size(), mesh.vertices.size()));
    seen.push_back(name);
  }
  write_vtp(path, mesh, metadata, arrays);
}

TriMesh read_vtp_with_arrays(const std::filesystem::path& path, VertexArrays& arrays) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IOError(fmt::format("{}: no such mesh file", path.string()));
  if (mesh_format_from_path(path) != MeshFormat::vtp)
    throw InvalidInputError(fmt::format("{}: vertex arrays are read from a .vtp file", path.string()));
  detail::check_vtk_xml_array_types(path);
  auto reader = vtkSmartPointer<detail::StringCheckedXmlReader<vtkXMLPolyDataReader>>::New();
  reader->SetFileName(path.c_str());
  detail::VtkMessages messages(reader);
  reader->Update();
  vtkPolyData* pd = reader->GetOutput();
  if (!messages.errors.empty() || !pd)
    throw InvalidInputError(fmt::format("{}: VTK could not read the mesh: {}", path.string(), messages.joined()));
  arrays.clear();
  vtkPointData* point_data = pd->GetPointData();
  for (int i = 0; point_data && i < point_data->GetNumberOfArrays(); ++i) {
    vtkDataArray* a = point_data->GetArray(i);
    if (!a || !a->GetName() || a->GetNumberOfComponents() != 1) continue;
    std::vector<float> values(static_cast<std::size_t>(a->GetNumberOfTuples()));
    for (vtkIdType k = 0; k < a->GetNumberOfTuples(); ++k)
      values[static_cast<std::size_t>(k)] = static_cast<float>(a->GetTuple1(k));
    arrays.emplace_back(a->GetName(), std::move(values));
  }
  return from_polydata(pd, path);
}

}  // namespace ivorybill::io
