#include "qa/headless_display.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <set>
#include <thread>
#include <vector>

#include "support/test_support.h"

using ::testing::HasSubstr;
using ::testing::Not;

namespace ivorybill::qa {
namespace {

TEST(HeadlessDisplay, GivesADisplayAndSetsDisplayVariable) {
  ensure_display();
  const std::string d = current_display();
  ASSERT_FALSE(d.empty());
  const char* env = std::getenv("DISPLAY");
  ASSERT_NE(env, nullptr);
  EXPECT_EQ(d, env);
}

TEST(HeadlessDisplay, IsIdempotentAcrossThreads) {
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) threads.emplace_back([] { ensure_display(); });
  for (auto& t : threads) t.join();
  const std::string first = current_display();
  ensure_display();
  EXPECT_EQ(current_display(), first);
}

TEST(HeadlessDisplay, OptionsValidate) {
  EXPECT_EQ(DisplayOptions{}.validate(), "");
  DisplayOptions o;
  o.screen = "1280x1024";
  EXPECT_THAT(o.validate(), HasSubstr("WIDTHxHEIGHTxDEPTH"));
  o = {};
  o.start_timeout_s = 0;
  EXPECT_THAT(o.validate(), HasSubstr("start_timeout_s"));
}

// Runs in a child process (below) with no DISPLAY and IVORYBILL_XVFB pointing nowhere: a fresh process is
// the only honest test, since ensure_display() keeps its first success for the life of the process.
TEST(HeadlessDisplayChild, MissingXvfbSaysHowToRunHeadless) {
  if (!std::getenv("IVORYBILL_QA_DISPLAY_CHILD"))
    GTEST_SKIP() << "runs only as the child of MissingXvfbGivesAClearMessage";
  try {
    ensure_display();
    FAIL() << "ensure_display() succeeded without DISPLAY and Xvfb";
  } catch (const DisplayUnavailableError& e) {
    std::string m = e.what();
    EXPECT_THAT(m, HasSubstr("DISPLAY is not set"));
    EXPECT_THAT(m, HasSubstr("/nonexistent/Xvfb"));
    EXPECT_THAT(m, HasSubstr("apt-get install xvfb"));
    EXPECT_THAT(m, HasSubstr("xvfb-run -a"));
  }
}

TEST(HeadlessDisplay, MissingXvfbGivesAClearMessage) {
  auto r = ivorybill::testing::run_command(
      "env -u DISPLAY IVORYBILL_QA_DISPLAY_CHILD=1 IVORYBILL_XVFB=/nonexistent/Xvfb /proc/" +
      std::to_string(::getpid()) + "/exe --gtest_filter=HeadlessDisplayChild.MissingXvfbSaysHowToRunHeadless");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1 test"));
  EXPECT_THAT(r.output, Not(HasSubstr("SKIPPED"))) << r.output;
}

}  // namespace
}  // namespace ivorybill::qa
