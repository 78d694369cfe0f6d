#include "qa/raster_canvas.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>

#include <vtkFreeTypeTools.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkStdString.h>
#include <vtkTextProperty.h>

namespace ivorybill::qa {
namespace {

// vtkFreeTypeTools is a process-wide singleton with a glyph cache and no locking of its own.
std::mutex& freetype_mutex() {
  static std::mutex m;
  return m;
}

void configure(vtkTextProperty* p, const TextStyle& s) {
  p->SetFontFamilyToArial();
  p->SetFontSize(s.font_px);
  p->SetBold(s.bold);
  p->SetItalic(false);
  p->SetShadow(false);
  p->SetColor(s.colour.r / 255.0, s.colour.g / 255.0, s.colour.b / 255.0);
  p->SetOpacity(1.0);
  p->SetBackgroundOpacity(0.0);
  p->SetJustificationToLeft();
  p->SetVerticalJustificationToBottom();
  p->SetOrientation(s.rotation_deg);
}

}  // namespace

void fill_rect(RgbImage& im, int x0, int y0, int x1, int y1, Rgb8 c) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0), x1 = std::min(x1, im.width), y1 = std::min(y1, im.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) im.set(x, y, c);
}

void blend_rect(RgbImage& im, int x0, int y0, int x1, int y1, Rgb8 c, double a) {
  a = std::clamp(a, 0.0, 1.0);
  x0 = std::max(x0, 0), y0 = std::max(y0, 0), x1 = std::min(x1, im.width), y1 = std::min(y1, im.height);
  auto mix = [a](std::uint8_t under, std::uint8_t over) {
    return static_cast<std::uint8_t>(std::lround(under * (1.0 - a) + over * a));
  };
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      Rgb8 u = im.at(x, y);
      im.set(x, y, {mix(u.r, c.r), mix(u.g, c.g), mix(u.b, c.b)});
    }
}

void draw_line(RgbImage& im, int x0, int y0, int x1, int y1, Rgb8 c, int thickness) {
  // Bresenham, each step stamping a thickness x thickness square centred on the line.
  const int lo = -(thickness - 1) / 2, hi = thickness / 2;
  int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1, err = dx + dy;
  for (;;) {
    for (int oy = lo; oy <= hi; ++oy)
      for (int ox = lo; ox <= hi; ++ox)
        if (im.contains(x0 + ox, y0 + oy)) im.set(x0 + ox, y0 + oy, c);
    if (x0 == x1 && y0 == y1) break;
    int e2 = 2 * err;
    if (e2 >= dy) err += dy, x0 += sx;
    if (e2 <= dx) err += dx, y0 += sy;
  }
}

void draw_frame(RgbImage& im, int x0, int y0, int x1, int y1, Rgb8 c, int t) {
  fill_rect(im, x0, y0, x1, y0 + t, c);
  fill_rect(im, x0, y1 - t, x1, y1, c);
  fill_rect(im, x0, y0, x0 + t, y1, c);
  fill_rect(im, x1 - t, y0, x1, y1, c);
}

TextBox measure_text(const std::string& text, const TextStyle& style) {
  // Measured by rendering, exactly as draw_text() does: FreeType's bounding box and the rendered image
  // differ by a few pixels of padding, which shows when a label sits on a backing box.
  if (text.empty()) return {};
  std::lock_guard lock(freetype_mutex());
  vtkNew<vtkTextProperty> p;
  configure(p, style);
  vtkNew<vtkImageData> glyphs;
  int dims[2] = {0, 0};
  if (!vtkFreeTypeTools::GetInstance()->RenderString(p, vtkStdString(text), 72, glyphs, dims)) return {};
  return {dims[0], dims[1]};
}

TextBox draw_text(RgbImage& im, int x, int y_top, const std::string& text, const TextStyle& style) {
  if (text.empty()) return {};
  std::lock_guard lock(freetype_mutex());
  vtkNew<vtkTextProperty> p;
  configure(p, style);
  vtkNew<vtkImageData> glyphs;
  // The image is padded to powers of two (for VTK's textures); dims is the text's own size, starting at
  // the image's first pixel.
  int dims[2] = {0, 0};
  if (!vtkFreeTypeTools::GetInstance()->RenderString(p, vtkStdString(text), 72, glyphs, dims)) return {};
  int ext[6];
  glyphs->GetExtent(ext);
  const int w = std::min(dims[0], ext[1] - ext[0] + 1), h = std::min(dims[1], ext[3] - ext[2] + 1);
  if (w <= 0 || h <= 0 || glyphs->GetNumberOfScalarComponents() != 4) return {};
  int left = x;
  if (style.align == TextStyle::Align::center) left = x - w / 2;
  if (style.align == TextStyle::Align::right) left = x - w;
  // RGBA, row ext[2] = bottom: composite by alpha.
  for (int j = 0; j < h; ++j) {
    const int y = y_top + (h - 1 - j);
    for (int i = 0; i < w; ++i) {
      const int px = left + i;
      if (!im.contains(px, y)) continue;
      const auto* s = static_cast<const std::uint8_t*>(glyphs->GetScalarPointer(ext[0] + i, ext[2] + j, 0));
      const double a = s[3] / 255.0;
      if (a <= 0.0) continue;
      Rgb8 u = im.at(px, y);
      auto mix = [a](std::uint8_t under, std::uint8_t over) {
        return static_cast<std::uint8_t>(std::lround(under * (1.0 - a) + over * a));
      };
      im.set(px, y, {mix(u.r, s[0]), mix(u.g, s[1]), mix(u.b, s[2])});
    }
  }
  return {w, h};
}

}  // namespace ivorybill::qa
