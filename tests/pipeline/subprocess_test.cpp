#include "pipeline/subprocess.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "support/test_support.h"

namespace ivorybill {
namespace {

SubprocessResult sh(const std::string& script, double timeout = 10.0) {
  return run_subprocess({"/bin/sh", "-c", script}, timeout);
}

bool process_alive(pid_t pid) {
  // A zombie waiting for init to reap it counts as gone.
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  if (!stat) return false;
  std::string line;
  std::getline(stat, line);
  auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

TEST(Subprocess, CapturesStdoutStderrAndExitStatusSeparately) {
  auto r = sh("echo out; echo err >&2; exit 3");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.signal, 0);
  EXPECT_FALSE(r.timed_out);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.stdout_text, "out\n");
  EXPECT_EQ(r.stderr_text, "err\n");
  EXPECT_EQ(r.describe(), "exit status 3");
  EXPECT_TRUE(sh("true").ok());
}

TEST(Subprocess, ReportsTheSignalThatEndedTheChild) {
  auto r = sh("kill -KILL $$");
  EXPECT_EQ(r.exit_code, -1);
  EXPECT_EQ(r.signal, SIGKILL);
  EXPECT_NE(r.describe().find("signal 9"), std::string::npos) << r.describe();
}

TEST(Subprocess, ArgumentsReachTheProgramUnchanged) {
  const std::vector<std::string> args = {"a b", "it's", "\"q\"", "$HOME", "`id`", "", "x\ny", "*"};
  std::vector<std::string> argv = {"/usr/bin/printf", "[%s]"};
  argv.insert(argv.end(), args.begin(), args.end());
  auto r = run_subprocess(argv);
  ASSERT_TRUE(r.ok()) << r.stderr_text;
  std::string expected;
  for (const auto& a : args) expected += "[" + a + "]";
  EXPECT_EQ(r.stdout_text, expected);
}

TEST(Subprocess, ShellQuoteRoundTripsThroughSh) {
  const std::string weird = "a b 'c' \"d\" $e `f` \\g ; h | i & * \n j";
  auto r = sh("printf '%s' " + shell_quote(weird));
  ASSERT_TRUE(r.ok()) << r.stderr_text;
  EXPECT_EQ(r.stdout_text, weird);
  EXPECT_EQ(shell_quote(""), "''");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
}

TEST(Subprocess, TimeoutStopsTheChildAndItsChildren) {
  // The shell starts a background sleep (its pid printed first), then waits: both must be stopped.
  const auto t0 = std::chrono::steady_clock::now();
  SubprocessOptions o;
  o.argv = {"/bin/sh", "-c", "sleep 30 & echo $!; wait"};
  o.timeout_seconds = 0.4;
  auto r = run_subprocess(o);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.signal, SIGTERM);
  EXPECT_GE(elapsed, 0.35);
  // Far below the child's 30 s, far above the 0.4 s timeout: load on a shared machine cannot fail it.
  EXPECT_LT(elapsed, 10.0);
  EXPECT_NE(r.describe().find("timed out"), std::string::npos);
  const pid_t grandchild = std::stoi(r.stdout_text);
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    gone = !process_alive(grandchild);
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(gone) << "background child " << grandchild << " outlived the timeout";
}

TEST(Subprocess, ChildIgnoringSigtermIsKilledAfterTheGraceTime) {
  SubprocessOptions o;
  o.argv = {"/bin/sh", "-c", "trap '' TERM; sleep 30"};
  o.timeout_seconds = 0.3;
  o.kill_grace_seconds = 0.3;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_subprocess(o);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.signal, SIGKILL);
  EXPECT_GE(elapsed, 0.55);
  EXPECT_LT(elapsed, 10.0);  // far below the child's 30 s, far above timeout + grace (0.6 s)
}

TEST(Subprocess, BackgroundGrandchildHoldingThePipeDoesNotDelayTheResult) {
  const auto t0 = std::chrono::steady_clock::now();
  auto r = sh("sleep 20 & echo started");
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.stdout_text, "started\n");
  EXPECT_LT(elapsed, 10.0);  // waiting for the grandchild would take its 20 s; the shell alone, milliseconds
}

TEST(Subprocess, LargeOutputOnBothStreamsDoesNotDeadlock) {
  // 3 MB on each stream, far beyond a pipe's 64 KiB buffer.
  auto r = sh("head -c 3000000 /dev/zero; head -c 3000000 /dev/zero >&2");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.stdout_text.size(), 3000000u);
  EXPECT_EQ(r.stderr_text.size(), 3000000u);
  SubprocessOptions o;
  o.argv = {"/bin/sh", "-c", "head -c 100000 /dev/zero"};
  o.max_captured_bytes = 1000;
  auto capped = run_subprocess(o);
  EXPECT_TRUE(capped.ok());
  EXPECT_EQ(capped.stdout_text.size(), 1000u);
}

TEST(Subprocess, EnvironmentWorkingDirAndOutputFiles) {
  testing::ScratchDir dir;
  SubprocessOptions o;
  o.argv = {"/bin/sh", "-c", "echo \"$IVB_TEST_VALUE\"; pwd; echo e >&2"};
  o.environment = {{"IVB_TEST_VALUE", "forty two"}};
  o.working_dir = dir.path();
  o.stderr_file = dir / "err.txt";
  auto r = run_subprocess(o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.stdout_text, "forty two\n" + std::filesystem::canonical(dir.path()).string() + "\n");
  EXPECT_TRUE(r.stderr_text.empty());
  std::ifstream err(dir / "err.txt");
  std::stringstream ss;
  ss << err.rdbuf();
  EXPECT_EQ(ss.str(), "e\n");
  // The caller's environment passes through otherwise.
  ::setenv("IVB_TEST_INHERITED", "yes", 1);
  EXPECT_EQ(sh("echo $IVB_TEST_INHERITED").stdout_text, "yes\n");
  ::unsetenv("IVB_TEST_INHERITED");
}

TEST(Subprocess, MissingProgramThrowsResourceErrorNamingIt) {
  try {
    run_subprocess({"ivorybill-no-such-program-xyz"});
    FAIL() << "no exception";
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find("ivorybill-no-such-program-xyz"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("PATH"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_subprocess({"/nonexistent/dir/prog"}), ResourceError);
  EXPECT_THROW(run_subprocess(std::vector<std::string>{}), ConfigError);
}

TEST(Subprocess, FindExecutableSearchesPath) {
  auto sh_path = find_executable("sh");
  ASSERT_TRUE(sh_path.has_value());
  EXPECT_EQ(sh_path->filename(), "sh");
  EXPECT_FALSE(find_executable("ivorybill-no-such-program-xyz").has_value());
  EXPECT_TRUE(find_executable("/bin/sh").has_value());
  EXPECT_FALSE(find_executable("/etc/passwd").has_value());  // not executable
}

TEST(Subprocess, PollAndTerminateForConcurrentChildren) {
  SubprocessOptions slow;
  slow.argv = {"/bin/sh", "-c", "sleep 30"};
  slow.timeout_seconds = 0;  // no limit: terminate() ends it
  slow.kill_grace_seconds = 0.5;
  SubprocessOptions fast;
  fast.argv = {"/bin/sh", "-c", "echo done"};
  Subprocess a(slow);
  Subprocess b(fast);
  EXPECT_GT(a.pid(), 0);
  for (int i = 0; i < 200 && !b.poll(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(b.running());
  EXPECT_EQ(b.wait().stdout_text, "done\n");
  EXPECT_FALSE(a.poll());
  EXPECT_TRUE(a.running());
  a.terminate();
  EXPECT_FALSE(a.running());
  EXPECT_EQ(a.wait().signal, SIGTERM);
}

TEST(Subprocess, DestructorKillsARunningChild) {
  pid_t pid = -1;
  {
    SubprocessOptions o;
    o.argv = {"/bin/sh", "-c", "sleep 30"};
    Subprocess child(o);
    pid = child.pid();
    EXPECT_TRUE(process_alive(pid));
  }
  EXPECT_FALSE(process_alive(pid));
}

}  // namespace
}  // namespace ivorybill
