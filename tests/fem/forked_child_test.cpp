// Running code in a forked child under a deadline: what the child writes comes back whole, a slow child is
// killed at the deadline, a crash and an exception are told apart from a finished child.
#include "fem/forked_child.h"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <numeric>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::fem::detail {
namespace {

using End = ForkedOutcome::End;

TEST(ForkedChild, WhatTheChildWritesComesBackWhole) {
  // More than the pipe holds, so that the child blocks until the parent reads.
  std::vector<double> sent(3'000'000);
  std::iota(sent.begin(), sent.end(), 0.25);
  std::vector<double> got(sent.size());
  const ForkedOutcome o =
      run_in_forked_child([&](int fd) { write_all(fd, sent.data(), sizeof(double) * sent.size()); },
                          [&](ChildReader& r) { return r.read_exact(got.data(), sizeof(double) * got.size()); }, 30.0);
  EXPECT_EQ(o.end, End::completed);
  EXPECT_EQ(got, sent);
}

TEST(ForkedChild, SlowChildIsKilledAtTheDeadline) {
  const auto t0 = std::chrono::steady_clock::now();
  bool read = true;
  const ForkedOutcome o = run_in_forked_child([](int) { std::this_thread::sleep_for(std::chrono::seconds(30)); },
                                              [&](ChildReader& r) {
                                                char c;
                                                read = r.read_exact(&c, 1);
                                                EXPECT_TRUE(r.timed_out());
                                                return read;
                                              },
                                              0.2);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(o.end, End::timed_out);
  EXPECT_FALSE(read);
  EXPECT_GE(s, 0.2);
  EXPECT_LT(s, 2.0);
}

TEST(ForkedChild, ChildThatWritesAllButDoesNotExitIsKilledAtTheDeadline) {
  const ForkedOutcome o = run_in_forked_child(
      [](int fd) {
        const int x = 7;
        write_all(fd, &x, sizeof x);
        std::this_thread::sleep_for(std::chrono::seconds(30));
      },
      [](ChildReader& r) {
        int x = 0;
        return r.read_exact(&x, sizeof x) && x == 7;
      },
      0.3);
  EXPECT_EQ(o.end, End::timed_out);
  EXPECT_LT(o.seconds, 2.0);
}

TEST(ForkedChild, CrashIsASignalAndAnExceptionAnExitStatus) {
  // abort(), not a segmentation fault: sanitizer builds catch SIGSEGV themselves and exit instead.
  const ForkedOutcome crashed = run_in_forked_child([](int) { std::abort(); },
                                                    [](ChildReader& r) {
                                                      char c;
                                                      return r.read_exact(&c, 1);
                                                    },
                                                    10.0);
  EXPECT_EQ(crashed.end, End::signalled);
  EXPECT_EQ(crashed.signal, SIGABRT);
  EXPECT_NE(crashed.signal_description().find("SIGABRT"), std::string::npos) << crashed.signal_description();

  const ForkedOutcome threw = run_in_forked_child([](int) { throw InvalidInputError("in the child"); },
                                                  [](ChildReader& r) {
                                                    char c;
                                                    return r.read_exact(&c, 1);
                                                  },
                                                  10.0);
  EXPECT_EQ(threw.end, End::exited);
  EXPECT_EQ(threw.exit_status, kChildWorkThrew);

  // A child that ends before sending what the parent waits for.
  const ForkedOutcome short_write = run_in_forked_child(
      [](int fd) {
        const char c = 'x';
        write_all(fd, &c, 1);
      },
      [](ChildReader& r) {
        char c[2];
        return r.read_exact(c, 2);
      },
      10.0);
  EXPECT_EQ(short_write.end, End::exited);
  EXPECT_EQ(short_write.exit_status, 0);
}

TEST(ForkedChild, ParentThatStopsReadingEndsTheChild) {
  // The parent reads one of a million values; the child's next writes fail (EPIPE) and it exits by itself.
  const ForkedOutcome o = run_in_forked_child(
      [](int fd) {
        const std::vector<double> v(1'000'000, 1.0);
        for (int i = 0; i < 100; ++i)
          if (!write_all(fd, v.data(), sizeof(double) * v.size())) return;
      },
      [](ChildReader& r) {
        double x = 0.0;
        return r.read_exact(&x, sizeof x) && x == 1.0;
      },
      10.0);
  EXPECT_EQ(o.end, End::completed);
  EXPECT_LT(o.seconds, 5.0);
}

TEST(ForkedChild, ExceptionOfTheReaderIsPassedOnAfterTheChildIsReaped) {
  EXPECT_THROW(run_in_forked_child([](int) { std::this_thread::sleep_for(std::chrono::seconds(30)); },
                                   [](ChildReader&) -> bool { throw InvalidInputError("parent"); }, 10.0),
               InvalidInputError);
}

}  // namespace
}  // namespace ivorybill::fem::detail
