// job.dat's NALL blocks read back: two times with displacements and forces, 1-based ids to 0-based nodes,
// Fortran's three-digit exponents, other blocks skipped; malformed rows and a missing block named.
#include "fem/calculix_results.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::fem {
namespace {

using ::testing::HasSubstr;

const char* kDat = R"(
 displacements (vx,vy,vz) for set NALL and time  0.5000000E+00

         2  2.500000E-01  0.000000E+00 -1.000000E-03
         1  0.000000E+00  0.000000E+00  0.000000E+00

 forces (fx,fy,fz) for set NALL and time  0.5000000E+00

         1 -4.271661E-01 -4.319878E-01  0.123456-100
         2  4.271661E-01  0.000000E+00  0.000000E+00

 total force (fx,fy,fz) for set XMAX and time  0.5000000E+00

        4.271661E-01  0.000000E+00  0.000000E+00

 displacements (vx,vy,vz) for set NALL and time  0.2000000E+01

         1  0.000000E+00  0.000000E+00  0.000000E+00
         2  1.000000E+00  0.000000E+00  0.000000E+00
)";

std::string error_of(const std::string& text) {
  try {
    parse_calculix_dat(text, "job.dat");
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "none";
}

TEST(CalculixResults, ReadsTheNallBlocksPerTime) {
  const CalculixResults r = parse_calculix_dat(kDat, "job.dat");
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(r.frames[0].time, 0.5);
  EXPECT_EQ(r.frames[0].step, 1);
  ASSERT_EQ(r.frames[0].displacement_mm.size(), 2u);
  EXPECT_DOUBLE_EQ(r.frames[0].displacement_mm[1].x, 0.25);
  EXPECT_DOUBLE_EQ(r.frames[0].displacement_mm[1].z, -1e-3);
  ASSERT_EQ(r.frames[0].reaction_force_n.size(), 2u);
  EXPECT_DOUBLE_EQ(r.frames[0].reaction_force_n[0].x, -0.4271661);
  EXPECT_NEAR(r.frames[0].reaction_force_n[0].z, 0.123456e-100, 1e-110);
  EXPECT_EQ(r.frames[1].step, 2);
  EXPECT_TRUE(r.frames[1].reaction_force_n.empty());
  EXPECT_DOUBLE_EQ(r.end_of_step(2).displacement_mm[1].x, 1.0);
  EXPECT_THAT([&] { r.end_of_step(3); }, ::testing::Throws<InvalidInputError>());
}

TEST(CalculixResults, NamesTheFileAndLineOfWhatIsWrong) {
  std::string t = kDat;
  t.replace(t.find("2.500000E-01"), 12, "2.5000x0E-01");
  EXPECT_THAT(error_of(t), HasSubstr("job.dat line 4: expected 'node vx vy vz'"));
  t = kDat;
  t.replace(t.find("         1  0.000000E+00  0.000000E+00  0.000000E+00\n"), 9, "         2");
  EXPECT_THAT(error_of(t), HasSubstr("job.dat line 2: the displacements block of time 0.5 lists node 2"));
  t = kDat;
  t.replace(t.find("-4.271661E-01"), 13, "          NaN");
  EXPECT_THAT(error_of(t), HasSubstr("job.dat line 9"));
  EXPECT_THAT(error_of(" *ERROR reading *BOUNDARY\n"),
              HasSubstr("job.dat: no 'displacements (vx,vy,vz) for set NALL'"));
  EXPECT_THAT(error_of(""), HasSubstr("CalculiX stopped before its first converged increment"));
}

// Found by fuzzing (tests/fuzz/fuzz_calculix_dat.cpp): the step number is the time's ceiling as an int, and a
// time of 5e14 overflowed it (undefined behaviour) instead of being refused.
TEST(CalculixResults, TimeBeyondAnyStepIsRefused) {
  std::string t = kDat;
  t.replace(t.find("time  0.5000000E+00"), 19, "time  0.5000000E+15");
  EXPECT_THAT(error_of(t),
              HasSubstr("job.dat line 2: the time 500000000000000 of the displacements block is out of range "
                        "(|time| <= 1e+09)"));
  t = kDat;
  t.replace(t.find("time  0.2000000E+01"), 19, "time  0.1000000E+10");  // 1e9 itself is accepted
  EXPECT_EQ(parse_calculix_dat(t, "job.dat").frames.back().step, 1000000000);
}

}  // namespace
}  // namespace ivorybill::fem
