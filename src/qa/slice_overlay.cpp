#include "qa/slice_overlay.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "qa/raster_canvas.h"
#include "qa/scale_bar.h"

namespace ivorybill::qa {
namespace {

const Rgb8 kPaper{255, 255, 255};
const Rgb8 kInk{34, 34, 34};

}  // namespace

std::string SliceOverlayOptions::validate() const {
  if (min_long_side_px < 16 || min_long_side_px > 8192)
    return fmt::format("min_long_side_px {} is outside [16, 8192]", min_long_side_px);
  if (max_long_side_px < min_long_side_px || max_long_side_px > 8192)
    return fmt::format("max_long_side_px {} is outside [min_long_side_px={}, 8192]", max_long_side_px,
                       min_long_side_px);
  if (contour_px < 1 || contour_px > 16) return fmt::format("contour_px {} is outside [1, 16]", contour_px);
  return {};
}

SliceOverlayLayout write_slice_overlay_png(const GraySlice& slice, const std::vector<MaskOverlay>& overlays,
                                           const std::filesystem::path& png, const std::string& caption,
                                           const SliceOverlayOptions& options) {
  if (std::string why = options.validate(); !why.empty()) throw ConfigError("slice overlay options: " + why);
  const std::size_t n = static_cast<std::size_t>(std::max(slice.width, 0)) * std::max(slice.height, 0);
  if (slice.width <= 0 || slice.height <= 0 || slice.pixels.size() != n)
    throw InvalidInputError(fmt::format("slice overlay {}: slice is {}x{} with {} pixels", png.filename().string(),
                                        slice.width, slice.height, slice.pixels.size()));
  if (!(slice.spacing_x_mm > 0 && slice.spacing_y_mm > 0 && std::isfinite(slice.spacing_x_mm) &&
        std::isfinite(slice.spacing_y_mm)))
    throw InvalidInputError(fmt::format("slice overlay {}: spacing {} x {} mm is not positive", png.filename().string(),
                                        slice.spacing_x_mm, slice.spacing_y_mm));
  for (const auto& o : overlays)
    if (o.mask.size() != n)
      throw InvalidInputError(fmt::format("slice overlay {}: mask '{}' has {} pixels, the slice {}x{}",
                                          png.filename().string(), o.name, o.mask.size(), slice.width, slice.height));

  // Output pixels are square in mm, so anisotropic slices keep their true shape.
  const double extent_x = slice.width * slice.spacing_x_mm, extent_y = slice.height * slice.spacing_y_mm;
  const double long_mm = std::max(extent_x, extent_y);
  const double natural_long_px = std::max(extent_x / slice.spacing_x_mm, extent_y / slice.spacing_y_mm);
  const double long_px =
      std::clamp(natural_long_px, double(options.min_long_side_px), double(options.max_long_side_px));
  const double mm_per_px = long_mm / long_px;
  const int w = std::max(1, static_cast<int>(std::lround(extent_x / mm_per_px)));
  const int h = std::max(1, static_cast<int>(std::lround(extent_y / mm_per_px)));

  // Nearest-neighbour lookup from output pixel centres to slice pixels.
  std::vector<int> col(w), row(h);
  for (int x = 0; x < w; ++x)
    col[x] = std::min(slice.width - 1, static_cast<int>((x + 0.5) * mm_per_px / slice.spacing_x_mm));
  for (int y = 0; y < h; ++y)
    row[y] = std::min(slice.height - 1, static_cast<int>((y + 0.5) * mm_per_px / slice.spacing_y_mm));

  const int margin = 8, legend_h = 24, caption_h = caption.empty() ? 0 : 26;
  SliceOverlayLayout layout;
  layout.png_width = w + 2 * margin;
  layout.png_height = h + 2 * margin + legend_h + caption_h;
  layout.slice_left = margin, layout.slice_top = margin, layout.slice_width = w, layout.slice_height = h,
  layout.mm_per_px = mm_per_px;
  RgbImage im(layout.png_width, layout.png_height, kPaper);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t g = slice.pixels[static_cast<std::size_t>(row[y]) * slice.width + col[x]];
      im.set(margin + x, margin + y, {g, g, g});
    }

  // An outline pixel is inside the mask with a pixel outside (or the slice edge) within contour_px in
  // x or y: the band hugs the boundary from inside, so nested masks (bone inside skin) stay distinct.
  const int r = options.contour_px;
  std::vector<std::uint8_t> up(static_cast<std::size_t>(w) * h);
  for (const auto& o : overlays) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        up[static_cast<std::size_t>(y) * w + x] = o.mask[static_cast<std::size_t>(row[y]) * slice.width + col[x]] != 0;
    auto inside = [&](int x, int y) {
      return x >= 0 && y >= 0 && x < w && y < h && up[static_cast<std::size_t>(y) * w + x];
    };
    const Rgb8 c = to_rgb8(o.rgb);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!inside(x, y)) continue;
        bool edge = false;
        for (int d = 1; d <= r && !edge; ++d)
          edge = !inside(x - d, y) || !inside(x + d, y) || !inside(x, y - d) || !inside(x, y + d);
        if (edge) im.set(margin + x, margin + y, c);
      }
  }

  if (options.scale_bar) {
    // White bar with a dark rim reads on both dark air and bright bone.
    const ScaleBarLength bar = choose_scale_bar(w * mm_per_px, 0.2);
    const int bar_px = static_cast<int>(std::lround(bar.mm / mm_per_px));
    if (bar_px >= 8 && w > bar_px + 24 && h > 40) {
      const int x0 = margin + 12, y0 = margin + h - 20;
      fill_rect(im, x0 - 1, y0 - 1, x0 + bar_px + 1, y0 + 7, kInk);
      fill_rect(im, x0, y0, x0 + bar_px, y0 + 6, kPaper);
      TextStyle t{.font_px = 13, .colour = kPaper, .bold = true, .align = TextStyle::Align::center};
      TextBox box = measure_text(bar.label, t);
      const int tx = x0 + bar_px / 2, ty = y0 - box.height - 3;
      fill_rect(im, tx - box.width / 2 - 3, ty - 1, tx + box.width / 2 + 4, ty + box.height + 1, kInk);
      draw_text(im, tx, ty, bar.label, t);
    }
  }

  // Legend: a swatch and the name per overlay, then the caption.
  int lx = margin;
  const int ly = margin + h + 6;
  for (const auto& o : overlays) {
    fill_rect(im, lx, ly + 3, lx + 22, ly + 3 + 4, to_rgb8(o.rgb));
    lx += 28;
    lx += draw_text(im, lx, ly, o.name, TextStyle{.font_px = 13}).width + 18;
  }
  if (!caption.empty()) draw_text(im, margin, margin + h + legend_h + 4, caption, TextStyle{.font_px = 14});
  write_png(im, png);
  return layout;
}

}  // namespace ivorybill::qa
