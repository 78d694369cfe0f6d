// 8-bit RGB images in memory and as PNG files. Rows run top to bottom (row 0 = top), as in the PNG file
// and in a browser; VTK's images run bottom to top and are flipped at this boundary only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <glm/glm.hpp>

namespace ivorybill::qa {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

// A colour given as 0..1 doubles (as in the options structs) rounded to 8 bits.
Rgb8 to_rgb8(const glm::dvec3& rgb01);

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width*height*3, row 0 = top

  RgbImage() = default;
  RgbImage(int w, int h, Rgb8 fill);
  Rgb8 at(int x, int y) const {
    const std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
    return {p[0], p[1], p[2]};
  }
  void set(int x, int y, Rgb8 c) {
    std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
};

// PNG through vtkPNGWriter into memory, then written atomically (temporary file in the same folder,
// fsync, rename), so a reader never sees a half-written picture. Throws IOError.
void write_png(const RgbImage& image, const std::filesystem::path& png);
// Reads an 8-bit RGB or RGBA (alpha dropped) or grey PNG. Throws IOError / InvalidInputError.
RgbImage read_png(const std::filesystem::path& png);

}  // namespace ivorybill::qa
