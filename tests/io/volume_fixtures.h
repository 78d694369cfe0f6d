// Tiny volumes with known voxels and geometry for the reader tests, written byte by byte into files, and
// helpers to check geometry and error messages.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/image.h"
#include "io/gzip.h"
#include "support/test_support.h"

namespace ivorybill::io::fixtures {

// 4 × 3 × 2 voxels; value = i + 10 j + 100 k - 50, so each voxel tells where it came from.
inline ImageGeometry known_geometry() {
  ImageGeometry g;
  g.dims = {4, 3, 2};
  g.spacing = {0.5, 0.75, 2.0};
  g.origin = {10.0, -20.0, 30.0};
  // A rotation of 90° about S: i runs toward +P, j toward -L, k toward +S (mm, LPS).
  g.direction = glm::dmat3(glm::dvec3(0, 1, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 0, 1));
  return g;
}

inline std::int16_t known_value(std::int64_t i, std::int64_t j, std::int64_t k) {
  return static_cast<std::int16_t>(i + 10 * j + 100 * k - 50);
}

inline std::vector<std::int16_t> known_voxels() {
  std::vector<std::int16_t> v;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) v.push_back(known_value(i, j, k));
  return v;
}

inline Volume known_volume() {
  Volume v;
  v.geometry = known_geometry();
  v.voxels = known_voxels();
  return v;
}

// Stored bytes of `values` as T in the given byte order.
template <class T, class V>
std::string encode(const std::vector<V>& values, bool big_endian = false) {
  std::string out;
  for (V value : values) {
    T t = static_cast<T>(value);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &t, sizeof(T));
    if (big_endian)
      for (std::size_t n = 0; n < sizeof(T) / 2; ++n) std::swap(b[n], b[sizeof(T) - 1 - n]);
    out.append(reinterpret_cast<const char*>(b), sizeof(T));
  }
  return out;
}

inline std::string compress(const std::string& data, DeflateWriter::Wrapper wrapper = DeflateWriter::Wrapper::gzip) {
  std::string out;
  DeflateWriter w([&out](const unsigned char* d, std::size_t n) { out.append(reinterpret_cast<const char*>(d), n); }, 6,
                  wrapper);
  w.write(data.data(), data.size());
  w.finish();
  return out;
}

inline void write_file(const std::filesystem::path& path, const std::string& bytes) {
  testing::write_bytes(path, bytes.data(), bytes.size());
}

inline void expect_geometry_near(const ImageGeometry& actual, const ImageGeometry& expected, double tolerance = 1e-9) {
  EXPECT_EQ(actual.dims, expected.dims);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(actual.spacing[a], expected.spacing[a], tolerance) << "spacing " << a;
    EXPECT_NEAR(actual.origin[a], expected.origin[a], tolerance) << "origin " << a;
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(actual.direction[a][r], expected.direction[a][r], tolerance)
          << "direction column " << a << " row " << r;
  }
}

inline void expect_known_voxels(const Volume& v) {
  ASSERT_EQ(v.voxels.size(), 24u);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) EXPECT_EQ(v.at(i, j, k), known_value(i, j, k)) << i << "," << j << "," << k;
}

// Runs `f`, expects an exception of type E whose message contains every one of `parts`; returns it.
template <class E>
std::string expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
  } catch (const E& e) {
    std::string what = e.what();
    // IVORYBILL_PRINT_ERRORS=1 prints every message, to review what users will read.
    if (std::getenv("IVORYBILL_PRINT_ERRORS")) std::printf("    message: %s\n", what.c_str());
    for (const auto& p : parts) EXPECT_THAT(what, ::testing::HasSubstr(p));
    return what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no exception; expected one mentioning " << (parts.empty() ? "" : parts[0]);
  return {};
}

}  // namespace ivorybill::io::fixtures
