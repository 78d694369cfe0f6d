#include "qa/scale_bar.h"

#include <cmath>

#include <fmt/format.h>

namespace ivorybill::qa {

ScaleBarLength choose_scale_bar(double view_mm, double fraction) {
  const double want = view_mm * fraction;
  if (!(want > 0) || !std::isfinite(want)) return {1.0, "1 mm"};
  const double decade = std::pow(10.0, std::floor(std::log10(want)));
  double best = decade;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade <= want * 1.5) best = m * decade;  // largest round step not far above the wish
  return {best, fmt::format("{:g} mm", best)};
}

}  // namespace ivorybill::qa
