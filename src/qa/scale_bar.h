// The length of a scale bar: a round number of mm (1, 2 or 5 x 10^k) near a wanted fraction of the view.
#pragma once

#include <string>

namespace ivorybill::qa {

struct ScaleBarLength {
  double mm = 0;
  std::string label;  // "10 mm", "0.5 mm"
};

// view_mm: the width the bar sits in; fraction: the wanted bar length as a part of it (0..1).
ScaleBarLength choose_scale_bar(double view_mm, double fraction = 0.2);

}  // namespace ivorybill::qa
