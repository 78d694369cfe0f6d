#include "volume/hu_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::volume {
namespace {

using ::testing::HasSubstr;

// A population of voxels: normal values of `mean` and `sd` (sd 0: all at mean), `count` of them; or, when
// `uniform`, values spread evenly over mean ± sd.
struct Population {
  double mean, sd;
  int count;
  bool uniform = false;
};

// Deterministic normal deviates (splitmix64 and Box–Muller), so the test does not depend on the standard
// library's distributions.
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : state_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(next() >> 11) + 0.5) / 9007199254740992.0;
    const double u2 = (static_cast<double>(next() >> 11) + 0.5) / 9007199254740992.0;
    return std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
};

// Stored values of the populations, clipped to [lo, hi] (a detector's range), as int16 codes
// code = stored + offset; the voxels are in no particular spatial order (the histogram does not care).
Volume codes_of(const std::vector<Population>& populations, double lo, double hi, int offset, std::uint64_t seed = 7) {
  Normal normal(seed);
  Volume v;
  for (const auto& p : populations)
    for (int n = 0; n < p.count; ++n) {
      const double deviate = p.uniform ? -1 + 2 * (n + 0.5) / p.count : normal();
      const double stored = std::clamp(std::nearbyint(p.mean + p.sd * deviate), lo, hi);
      v.voxels.push_back(static_cast<std::int16_t>(stored + offset));
    }
  v.geometry.dims = {static_cast<std::int64_t>(v.voxels.size()), 1, 1};
  return v;
}

// A specimen scan in HU: mostly air, soft tissue, a little bone.
std::vector<Population> hu_scan(double noise = 20) {
  return {{-1000, noise, 300000}, {60, noise, 120000}, {700, 150, 8000}};
}

// The same scan under the affine map stored = a * HU + b.
std::vector<Population> mapped(const std::vector<Population>& hu, double a, double b) {
  std::vector<Population> out;
  for (const auto& p : hu) out.push_back({a * p.mean + b, std::abs(a) * p.sd, p.count});
  return out;
}

TEST(HuCalibration, HistogramOfCodesSpansTheirRangeAndMapsToValues) {
  Volume v = codes_of({{-5, 0, 3}, {2, 0, 1}}, -32768, 32767, 0);
  const CodeHistogram h = code_histogram(v, 2.0, 10.0);
  EXPECT_EQ(h.first_code, -5);
  ASSERT_EQ(h.counts.size(), 8u);
  EXPECT_EQ(h.counts[0], 3);
  EXPECT_EQ(h.counts[7], 1);
  EXPECT_EQ(h.total(), 4);
  EXPECT_DOUBLE_EQ(h.value(2), 14.0);
  EXPECT_EQ(h.quantile_code(0.5), -5);
  EXPECT_EQ(h.quantile_code(1.0), 2);
  EXPECT_THROW(code_histogram(v, 0.0, 0.0), ConfigError);
  EXPECT_THROW(code_histogram(Volume{}), InvalidInputError);
}

TEST(HuCalibration, HuScanIsDetectedAndLeftUnchanged) {
  const CodeHistogram h = code_histogram(codes_of(hu_scan(), -1024, 3071, 0));
  const HistogramModes m = find_air_and_tissue_modes(h);
  ASSERT_TRUE(m.found) << m.failure;
  EXPECT_NEAR(m.air, -1000, 3);
  EXPECT_NEAR(m.tissue, 60, 3);
  const HuCalibration c = calibrate_to_hu(h, {});
  EXPECT_TRUE(c.detected_hu);
  EXPECT_FALSE(c.calibrated);
  EXPECT_EQ(c.slope, 1.0);
  EXPECT_EQ(c.intercept, 0.0);
  EXPECT_TRUE(c.warnings.empty());
  EXPECT_THAT(c.method, HasSubstr("values are HU"));
  EXPECT_EQ(c.to_json()["detected_hu"], true);
}

TEST(HuCalibration, HuScanWithFieldOfViewPaddingIsStillHu) {
  std::vector<Population> p = hu_scan();
  p.push_back({-3024, 0, 200000});  // outside the reconstruction circle
  const HuCalibration c = calibrate_to_hu(code_histogram(codes_of(p, -3024, 3071, 0)), {});
  EXPECT_TRUE(c.detected_hu);
  EXPECT_FALSE(c.calibrated);
  EXPECT_NEAR(*c.air_value, -1000, 3);
  EXPECT_THAT(c.method, HasSubstr("fill values left out: -3024"));
}

// A micro-CT stack in uint16: stored = 12.5 (HU + 1024), up to 51187 (kept as code stored − 32768).
TEST(HuCalibration, Uint16GreyValuesAreCalibratedFromTheirModes) {
  const CodeHistogram h =
      code_histogram(codes_of(mapped(hu_scan(), 12.5, 12.5 * 1024), 0, 65535, -32768), 1.0, 32768.0);
  const HuCalibration c = calibrate_to_hu(h, {});
  EXPECT_FALSE(c.detected_hu);
  EXPECT_TRUE(c.calibrated);
  EXPECT_NEAR(*c.air_value, 12.5 * 24, 12.5 * 3);
  EXPECT_NEAR(*c.tissue_value, 12.5 * 1084, 12.5 * 3);
  EXPECT_NEAR(c.slope, 1 / 12.5, 0.005 / 12.5);
  // The stored value of HU h maps back to h within the mode error (3 HU at each point).
  for (double hu : {-1000.0, 60.0, 1000.0, 2000.0})
    EXPECT_NEAR(c.slope * 12.5 * (hu + 1024) + c.intercept, hu, 8) << hu;
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_THAT(c.warnings[0], HasSubstr("not HU"));
  EXPECT_EQ(c.to_json()["calibrated"], true);
}

// Detectors that clip negative attenuation to 0 cut the air population in half: its mode is the first code.
TEST(HuCalibration, AirClippedAtTheBottomOfTheRange) {
  const CodeHistogram h = code_histogram(codes_of({{0, 80, 300000}, {9000, 80, 100000}}, 0, 65535, -32768), 1, 32768);
  const HistogramModes m = find_air_and_tissue_modes(h);
  ASSERT_TRUE(m.found) << m.failure;
  // 8.5 stored levels per HU: within 5 HU. The clipped half of the air population, all at 0, pulls the
  // smoothed mode up a little.
  EXPECT_NEAR(m.air, 0, 42);
  EXPECT_NEAR(m.tissue, 9000, 42);
}

// A negative offset and a slope below 1: int16 values 0.75 HU − 2000 (air at −2750, tissue at −1955).
TEST(HuCalibration, NegativeOffsetAndCoarserSlope) {
  const HuCalibration c =
      calibrate_to_hu(code_histogram(codes_of(mapped(hu_scan(), 0.75, -2000), -32768, 32767, 0)), {});
  EXPECT_TRUE(c.calibrated);
  EXPECT_NEAR(*c.air_value, -2750, 3);
  EXPECT_NEAR(*c.tissue_value, -1955, 3);
  EXPECT_NEAR(c.slope, 1 / 0.75, 0.01);
  EXPECT_NEAR(c.slope * -2000 + c.intercept, 0, 6);  // HU 0 is stored as −2000
}

TEST(HuCalibration, SingleModeIsRefused) {
  const CodeHistogram h = code_histogram(codes_of({{30000, 200, 100000}}, 0, 65535, -32768), 1, 32768);
  const HistogramModes m = find_air_and_tissue_modes(h);
  EXPECT_FALSE(m.found);
  EXPECT_THAT(m.failure, HasSubstr("a single mode"));
  try {
    calibrate_to_hu(h, {});
    FAIL() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("a single mode"));
    EXPECT_THAT(e.what(), HasSubstr("are not HU"));
    EXPECT_THAT(e.what(), HasSubstr("load.calibrate"));
  }
  // One value only.
  const HistogramModes one =
      find_air_and_tissue_modes(code_histogram(codes_of({{30000, 0, 50}}, 0, 65535, -32768), 1, 32768));
  EXPECT_THAT(one.failure, HasSubstr("hold the value 30000"));
}

// Air, then a flat plateau with a weak population on it: a real bump, but its valley is more than half its height.
TEST(HuCalibration, NoSecondModeStandsOut) {
  const CodeHistogram h = code_histogram(
      codes_of({Population{5000, 100, 300000}, Population{12500, 7500, 500000, true}, Population{12000, 300, 20000}}, 0,
               65535, -32768),
      1, 32768);
  const HistogramModes m = find_air_and_tissue_modes(h);
  EXPECT_FALSE(m.found);
  EXPECT_THAT(m.failure, HasSubstr("no second mode stands out above the air/background peak"));
  EXPECT_THROW(calibrate_to_hu(h, {}), InvalidInputError);
}

TEST(HuCalibration, ModesTooFewLevelsApartAreRefused) {
  const HistogramModes m =
      find_air_and_tissue_modes(code_histogram(codes_of({{100, 0.6, 30000}, {106, 0.6, 10000}}, 0, 255, 0)));
  EXPECT_FALSE(m.found);
  EXPECT_THAT(m.failure, HasSubstr("stored levels apart"));
}

// Values that cannot be checked but lie on the HU scale are kept, with a warning.
TEST(HuCalibration, UncheckableValuesOnTheHuScaleAreKeptWithAWarning) {
  const HuCalibration c = calibrate_to_hu(code_histogram(codes_of({{40, 5, 1000}}, -1024, 3071, 0)), {});
  EXPECT_TRUE(c.detected_hu);
  EXPECT_FALSE(c.calibrated);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_THAT(c.warnings[0], HasSubstr("could not be checked"));
}

// Air at −1000 but a second population at +1000 (bone only): HU by the air peak, with a warning.
TEST(HuCalibration, AirAsInHuWithoutSoftTissueIsHuWithAWarning) {
  const HuCalibration c =
      calibrate_to_hu(code_histogram(codes_of({{-1000, 0, 144}, {1000, 0, 48}}, -1024, 3071, 0)), {});
  EXPECT_TRUE(c.detected_hu);
  EXPECT_EQ(c.slope, 1.0);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_THAT(c.warnings[0], HasSubstr("is not soft tissue"));
}

TEST(HuCalibration, TwoPointsAndNone) {
  const HuCalibration c = two_point_calibration(1000, 2060);
  EXPECT_DOUBLE_EQ(c.slope, 1.0);
  EXPECT_DOUBLE_EQ(c.intercept, -2000.0);
  EXPECT_TRUE(c.calibrated);
  EXPECT_EQ(c.mode, CalibrationMode::two_point);
  const CodeHistogram any = code_histogram(codes_of({{1, 0, 1}}, 0, 1, 0));
  const HuCalibration t = calibrate_to_hu(any, {CalibrationMode::two_point, 0, 5300});
  EXPECT_DOUBLE_EQ(t.slope * 5300 + t.intercept, 60.0);
  EXPECT_DOUBLE_EQ(t.intercept, -1000.0);
  const HuCalibration n = calibrate_to_hu(any, {CalibrationMode::none});
  EXPECT_FALSE(n.calibrated);
  EXPECT_FALSE(n.detected_hu);
  EXPECT_EQ(n.to_json()["mode"], "none");
}

TEST(HuCalibration, AirAboveTissueIsRefused) {
  try {
    two_point_calibration(5000, 3000);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("the air value 5000 must be below the soft-tissue value 3000"));
    EXPECT_THAT(e.what(), HasSubstr("inverted contrast"));
  }
  EXPECT_THROW(two_point_calibration(3000, 3000), ConfigError);
  EXPECT_THROW(two_point_calibration(NAN, 3000), ConfigError);
}

}  // namespace
}  // namespace ivorybill::volume
