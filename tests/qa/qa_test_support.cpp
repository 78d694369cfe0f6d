#include "qa_test_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

namespace ivorybill::qa::testing {

TriMesh make_sphere(double radius, glm::dvec3 centre, int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<glm::dvec3> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                               {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p = glm::normalize(p);
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      std::pair<int, int> key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (auto [a, b, c] : f) {
      int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      next.push_back({a, ab, ca});
      next.push_back({b, bc, ab});
      next.push_back({c, ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  TriMesh m;
  for (auto& p : v) m.vertices.push_back(centre + p * radius);
  for (auto& t3 : f) m.triangles.push_back({t3[0], t3[1], t3[2]});
  return m;
}

TriMesh make_box(glm::dvec3 c, glm::dvec3 h) {
  TriMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(c + glm::dvec3((i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z));
  // Faces as quads CCW seen from outside, split into two triangles.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

double fraction_of(const RgbImage& im, Rgb8 c) {
  std::size_t n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) n += im.at(x, y) == c;
  return static_cast<double>(n) / (static_cast<double>(im.width) * im.height);
}

ImageDifference compare(const RgbImage& a, const RgbImage& b) {
  ImageDifference d;
  if (a.width != b.width || a.height != b.height) return {255, 255, 1};
  std::size_t differing = 0;
  double sum = 0;
  for (std::size_t i = 0; i < a.rgb.size(); i += 3) {
    bool differs = false;
    for (int k = 0; k < 3; ++k) {
      int e = std::abs(int(a.rgb[i + k]) - int(b.rgb[i + k]));
      sum += e;
      d.max = std::max(d.max, e);
      differs |= e != 0;
    }
    differing += differs;
  }
  d.mean = sum / static_cast<double>(a.rgb.size());
  d.fraction_differing = static_cast<double>(differing) / (a.rgb.size() / 3.0);
  return d;
}

void keep_for_viewing(const std::filesystem::path& png) {
  const char* keep = std::getenv("IVORYBILL_QA_KEEP");
  if (!keep || !*keep) return;
  std::filesystem::create_directories(keep);
  std::filesystem::copy_file(png, std::filesystem::path(keep) / png.filename(),
                             std::filesystem::copy_options::overwrite_existing);
}

}  // namespace ivorybill::qa::testing
