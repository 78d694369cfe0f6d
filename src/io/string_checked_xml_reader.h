// Private to src/io: a VTK XML reader (vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader, vtkXMLImageDataReader)
// that cannot be made to write past a String array.
//
// VTK 9.1 reads a String array 1024 characters at a time and stores every complete string of each read into the
// array, which it sized from NumberOfTuples (or from the piece's points or cells), without checking that size:
// a String array holding more strings than that writes past its end (ASan: heap-buffer-overflow in
// vtkXMLReader::ReadArrayValues, found by fuzzing), whatever its encoding -- ASCII under any format attribute
// but "binary", base64 inline, or appended. So a String array is read into one with room for a whole read more,
// and one with more strings than its size, or fewer, is refused with a VTK error event (which VtkMessages and the
// volume readers' observers turn into the reader's error) instead of handed on.
#pragma once

#include <string>

#include <vtkCommand.h>
#include <vtkNew.h>
#include <vtkStringArray.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLReader.h>

namespace ivorybill::io::detail {

// The characters VTK 9.1 reads from a String array at a time (svtkXMLDataReaderReadArrayValues's buffer): at
// most that many complete strings arrive past the array's end.
inline constexpr vtkIdType kVtkStringReadChars = 1024;

template <class Reader>
class StringCheckedXmlReader : public Reader {
 public:
  static StringCheckedXmlReader* New() {
    auto* reader = new StringCheckedXmlReader;
    reader->InitializeObjectBase();
    return reader;
  }

 protected:
  int ReadArrayValues(vtkXMLDataElement* da, vtkIdType arrayIndex, vtkAbstractArray* array, vtkIdType startIndex,
                      vtkIdType numValues, vtkXMLReader::FieldType type) override {
    auto* strings = vtkStringArray::SafeDownCast(array);
    if (!strings || numValues <= 0) return Reader::ReadArrayValues(da, arrayIndex, array, startIndex, numValues, type);
    const vtkIdType end = arrayIndex + numValues;
    vtkNew<vtkStringArray> roomy;
    roomy->SetNumberOfValues(end + kVtkStringReadChars + 1);
    // A string VTK reads never holds a 0 character (each one ends at the first), so this marks the first slot
    // past the array until VTK writes a string there.
    const vtkStdString unwritten(std::string(1, '\0'));
    roomy->SetValue(end, unwritten);
    const int ok = Reader::ReadArrayValues(da, arrayIndex, roomy, startIndex, numValues, type);
    const bool too_many = roomy->GetValue(end) != unwritten;
    if (too_many || !ok) {
      const char* name = da->GetAttribute("Name");
      std::string message = "the String array '" + std::string(name ? name : "") + "' " +
                            (too_many ? "holds more than" : "cannot be read as") + " its " + std::to_string(numValues) +
                            " strings (NumberOfTuples x NumberOfComponents, or its piece's points or cells)";
      this->InvokeEvent(vtkCommand::ErrorEvent, message.data());
      // For a point or cell array VTK's own message about a failed read takes the array as a numeric one and
      // dereferences a null pointer for a String array, so the failure is reported here and the read goes on
      // (the error refuses the file all the same).
      return type == vtkXMLReader::OTHER ? 0 : 1;
    }
    for (vtkIdType k = arrayIndex; k < end; ++k) strings->SetValue(k, roomy->GetValue(k));
    return ok;
  }
};

}  // namespace ivorybill::io::detail
