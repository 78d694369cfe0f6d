// Drawing on an RgbImage without a display: rectangles, lines, alpha blends and FreeType text (VTK's
// bundled font through vtkFreeTypeTools, which needs no OpenGL context). The slice overlay and the
// histogram chart are drawn with these, so they come out even where no X display can be had.
// Coordinates are pixels, x right, y down, (0,0) the top-left pixel.
#pragma once

#include <string>

#include "qa/png_image.h"

namespace ivorybill::qa {

// Pixels x0 <= x < x1, y0 <= y < y1 (clipped to the image).
void fill_rect(RgbImage& image, int x0, int y0, int x1, int y1, Rgb8 colour);
// Blends colour over the rectangle with the given opacity (0..1).
void blend_rect(RgbImage& image, int x0, int y0, int x1, int y1, Rgb8 colour, double opacity);
// A straight line of the given thickness (px), ends included.
void draw_line(RgbImage& image, int x0, int y0, int x1, int y1, Rgb8 colour, int thickness = 1);
// A rectangle outline of the given thickness drawn inside x0..x1-1, y0..y1-1.
void draw_frame(RgbImage& image, int x0, int y0, int x1, int y1, Rgb8 colour, int thickness = 1);

struct TextStyle {
  int font_px = 14;  // nominal font size, pixels (72 dpi points)
  Rgb8 colour{34, 34, 34};
  bool bold = false;
  enum class Align { left, center, right } align = Align::left;  // relative to the x given
  double rotation_deg = 0;                                       // counter-clockwise; 90 for a vertical axis title
};

struct TextBox {
  int width = 0, height = 0;  // pixels covered
};
// The box the text would cover.
TextBox measure_text(const std::string& text, const TextStyle& style);
// Draws text with its box's top edge at y_top; x is the left edge, centre or right edge per style.align.
// Returns the box. UTF-8 text.
TextBox draw_text(RgbImage& image, int x, int y_top, const std::string& text, const TextStyle& style);

}  // namespace ivorybill::qa
