#include "qa/image_difference.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>

namespace ivorybill::qa {
namespace {

void check_level(const char* what, int v) {
  if (v < 0 || v > 255) throw InvalidInputError(fmt::format("image difference: {} {} is outside [0, 255]", what, v));
}

void check_sizes(const RgbImage& a, const RgbImage& b) {
  if (a.width != b.width || a.height != b.height)
    throw InvalidInputError(fmt::format("image difference: the images differ in size, {}x{} and {}x{} px", a.width,
                                        a.height, b.width, b.height));
}

int pixel_difference(const RgbImage& a, const RgbImage& b, std::size_t i) {
  const std::uint8_t* p = &a.rgb[i * 3];
  const std::uint8_t* q = &b.rgb[i * 3];
  return std::max({std::abs(p[0] - q[0]), std::abs(p[1] - q[1]), std::abs(p[2] - q[2])});
}

}  // namespace

ImageDifference compare_images(const RgbImage& a, const RgbImage& b, int tolerance) {
  check_sizes(a, b);
  check_level("tolerance", tolerance);
  ImageDifference d;
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height;
  if (n == 0) return d;
  double sum = 0;
  int max = 0;
  std::size_t differing = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int v = pixel_difference(a, b, i);
    sum += v;
    max = std::max(max, v);
    differing += v > tolerance;
  }
  d.mean_abs = sum / static_cast<double>(n);
  d.max_abs = max;
  d.fraction_differing = static_cast<double>(differing) / static_cast<double>(n);
  return d;
}

Rgb8 yellow_scale(int d, int full_scale) {
  if (d <= 0 || full_scale <= 0) return {0, 0, 0};
  // Yellow to 80 % of full scale: differences stand out on black without looking like a render; the last
  // fifth whitens so the largest differences are unmistakable.
  const double t = std::min(1.0, static_cast<double>(d) / full_scale);
  const double yellow = std::min(1.0, t / 0.8), white = std::max(0.0, (t - 0.8) / 0.2);
  const auto level = [](double x) { return static_cast<std::uint8_t>(std::lround(255.0 * x)); };
  return {level(yellow), level(yellow), level(white)};
}

RgbImage difference_image(const RgbImage& a, const RgbImage& b, int tolerance, int full_scale) {
  check_sizes(a, b);
  check_level("tolerance", tolerance);
  check_level("full scale", full_scale);
  const std::size_t n = static_cast<std::size_t>(a.width) * a.height;
  if (full_scale == 0)
    for (std::size_t i = 0; i < n; ++i) full_scale = std::max(full_scale, pixel_difference(a, b, i));
  RgbImage out(a.width, a.height, {0, 0, 0});
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const int v = pixel_difference(a, b, static_cast<std::size_t>(y) * a.width + x);
      if (v > tolerance) out.set(x, y, yellow_scale(v, full_scale));
    }
  return out;
}

ImageDifference write_difference_png(const std::filesystem::path& a_png, const std::filesystem::path& b_png,
                                     const std::filesystem::path& out_png, int tolerance, int full_scale) {
  const RgbImage a = read_png(a_png), b = read_png(b_png);
  if (a.width != b.width || a.height != b.height)
    throw InvalidInputError(fmt::format("image difference: {} is {}x{} px but {} is {}x{} px", a_png.string(), a.width,
                                        a.height, b_png.string(), b.width, b.height));
  const ImageDifference d = compare_images(a, b, tolerance);
  write_png(difference_image(a, b, tolerance, full_scale), out_png);
  return d;
}

}  // namespace ivorybill::qa
