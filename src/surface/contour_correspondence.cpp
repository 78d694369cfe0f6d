#include "surface/contour_correspondence.h"

#include <algorithm>
#include <numeric>

#include "core/error.h"

namespace ivorybill::surface {

SlabCorrespondence correspond_contours(const SliceContours& lower, const SliceContours& upper) {
  if (lower.nx != upper.nx || lower.ny != upper.ny)
    throw InvalidInputError("contour correspondence: the two slices come from different grids");
  SlabCorrespondence out;
  std::pair<int, int> last{-1, -1};
  for (std::size_t p = 0; p < lower.owner.size(); ++p) {
    const int a = lower.owner[p], b = upper.owner[p];
    if (a < 0 || b < 0) continue;
    if (lower.contours[static_cast<std::size_t>(a)].hole() != upper.contours[static_cast<std::size_t>(b)].hole()) continue;
    if (a == last.first && b == last.second) continue;  // runs along a row repeat the same pair
    last = {a, b};
    out.edges.push_back(last);
  }
  std::sort(out.edges.begin(), out.edges.end());
  out.edges.erase(std::unique(out.edges.begin(), out.edges.end()), out.edges.end());

  // Union-find over lower contours [0, nl) and upper contours [nl, nl + nu).
  const int nl = static_cast<int>(lower.contours.size()), nu = static_cast<int>(upper.contours.size());
  std::vector<int> root(static_cast<std::size_t>(nl + nu));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[static_cast<std::size_t>(x)] != x) x = root[static_cast<std::size_t>(x)] = root[static_cast<std::size_t>(root[static_cast<std::size_t>(x)])];
    return x;
  };
  for (const auto& [a, b] : out.edges) root[static_cast<std::size_t>(find(a))] = find(nl + b);
  std::vector<int> group_of(static_cast<std::size_t>(nl + nu), -1);
  for (int x = 0; x < nl + nu; ++x) {
    const int r = find(x);
    if (group_of[static_cast<std::size_t>(r)] < 0) {
      group_of[static_cast<std::size_t>(r)] = static_cast<int>(out.groups.size());
      out.groups.emplace_back();
    }
    ContourGroup& g = out.groups[static_cast<std::size_t>(group_of[static_cast<std::size_t>(r)])];
    if (x < nl)
      g.lower.push_back(x);
    else
      g.upper.push_back(x - nl);
  }
  return out;
}

}  // namespace ivorybill::surface
