#include "qa/png_image.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkUnsignedCharArray.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace ivorybill::qa {

Rgb8 to_rgb8(const glm::dvec3& c) {
  auto q = [](double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  return {q(c.r), q(c.g), q(c.b)};
}

RgbImage::RgbImage(int w, int h, Rgb8 fill) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3) {
  for (std::size_t i = 0; i < rgb.size(); i += 3) rgb[i] = fill.r, rgb[i + 1] = fill.g, rgb[i + 2] = fill.b;
}

void write_png(const RgbImage& image, const std::filesystem::path& png) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw InvalidInputError(fmt::format("write_png {}: image is {}x{} with {} bytes", png.string(), image.width,
                                        image.height, image.rgb.size()));
  vtkNew<vtkImageData> data;
  data->SetDimensions(image.width, image.height, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* dst = static_cast<std::uint8_t*>(data->GetScalarPointer());
  const std::size_t row = static_cast<std::size_t>(image.width) * 3;
  for (int y = 0; y < image.height; ++y)  // VTK row 0 is the bottom
    std::memcpy(dst + static_cast<std::size_t>(image.height - 1 - y) * row,
                image.rgb.data() + static_cast<std::size_t>(y) * row, row);
  vtkNew<vtkPNGWriter> writer;
  writer->SetInputData(data);
  writer->WriteToMemoryOn();
  writer->SetCompressionLevel(2);  // level 6: zlib 9.6 % of a sample run's CPU (2: 6 %) for ~9 % smaller files
  writer->Write();
  vtkUnsignedCharArray* bytes = writer->GetResult();
  if (writer->GetErrorCode() != 0 || !bytes || bytes->GetNumberOfValues() == 0)
    throw IOError(fmt::format("cannot encode PNG for {}", png.string()));
  write_file_atomic(png, std::string_view(reinterpret_cast<const char*>(bytes->GetPointer(0)),
                                          static_cast<std::size_t>(bytes->GetNumberOfValues())));
}

RgbImage read_png(const std::filesystem::path& png) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(png, ec))
    throw IOError(fmt::format("cannot read PNG {}: no such file", png.string()));
  vtkNew<vtkPNGReader> reader;
  if (!reader->CanReadFile(png.c_str())) throw InvalidInputError(fmt::format("{} is not a PNG file", png.string()));
  reader->SetFileName(png.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  const int comps = data->GetNumberOfScalarComponents();
  if (data->GetScalarType() != VTK_UNSIGNED_CHAR || comps < 1 || comps > 4 || dims[0] <= 0 || dims[1] <= 0)
    throw InvalidInputError(fmt::format("{}: only 8-bit grey/RGB/RGBA PNGs are read here", png.string()));
  RgbImage out(dims[0], dims[1], {});
  const auto* src = static_cast<const std::uint8_t*>(data->GetScalarPointer());
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const std::uint8_t* p = src + (static_cast<std::size_t>(out.height - 1 - y) * out.width + x) * comps;
      out.set(x, y, comps >= 3 ? Rgb8{p[0], p[1], p[2]} : Rgb8{p[0], p[0], p[0]});
    }
  return out;
}

}  // namespace ivorybill::qa
