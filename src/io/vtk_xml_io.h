// Private to src/io: what its VTK XML readers and writers (.vtp, .vtu) share. VTK's error events collected as
// messages instead of console output, and the atomic write of a VTK XML file: into "<path>.tmp-XXXXXXXX" in the
// same folder (VTK writers want a file name), appended raw data, zlib level 1, 64-bit headers, fsynced and
// renamed over the path, the folder fsynced so the rename survives a crash; a full disk is said as such.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <vtkCallbackCommand.h>
#include <vtkNew.h>

class vtkAlgorithm;
class vtkDataObject;
class vtkXMLWriter;

namespace ivorybill::io::detail {

struct VtkMessages {
  std::vector<std::string> errors;
  vtkNew<vtkCallbackCommand> callback;
  explicit VtkMessages(vtkAlgorithm* algorithm);
  std::string joined() const;  // "unknown error" when VTK said nothing
};

// VTK 9.1's XML readers crash (a null array dereferenced in vtkXMLReader::ReadXMLInformation) on a field-data
// Array or a DataArray whose type attribute is missing or names no VTK type, so the readers of .vtp, .vtu and .vti
// files check the types first: every <DataArray> and <Array> of the XML part (up to <AppendedData>) must say one
// of Int8 ... UInt64, Float32, Float64, String or Bit. InvalidInputError naming the file, the element, its byte
// offset and the type otherwise. A file that cannot be opened is left to the reader to report.
void check_vtk_xml_array_types(const std::filesystem::path& path);

// Writes `data` with `writer` atomically (see above). IOError naming the path, with VTK's messages (`what` names
// the data in them: "the PolyData", "the unstructured grid").
void write_vtk_xml_atomic(const std::filesystem::path& path, vtkXMLWriter* writer, vtkDataObject* data,
                          const std::string& what);

}  // namespace ivorybill::io::detail
