#include "cli/progress_display.h"

#include <semaphore.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include <fmt/format.h>

namespace ivorybill::cli {
namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};
sem_t g_wake;  // posted by the handler (sem_post is async-signal-safe), awaited by the watchdog

// Work that reports progress stops within a report or two. Work that does not (a library call with no
// callback, a loop nobody gave a cancellation point) would otherwise keep a signalled process alive until
// SIGKILL; past this grace, or at a second signal, the process ends at once. A run's directory then has no
// complete manifest (it is removed when a run starts), so it does not look finished. 30 s leaves a sweep
// the time to stop its children (SIGTERM, SIGKILL 2 s later) and cancel its Slurm jobs.
constexpr int kGraceSeconds = 30;

void say(const char* text) {
  ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  (void)ignored;
}

void on_signal(int signal) {
  if (g_interrupted.exchange(true)) {
    say("\nivorybill: interrupted again; stopping at once\n");
    ::_exit(128 + signal);
  }
  g_signal = signal;
  ::sem_post(&g_wake);
}

void watchdog() {
  while (::sem_wait(&g_wake) != 0) {
  }
  std::this_thread::sleep_for(std::chrono::seconds(kGraceSeconds));
  std::fprintf(stderr, "\nivorybill: the work in progress did not stop within %d s of the signal; stopping at once\n",
               kGraceSeconds);
  ::_exit(128 + g_signal.load());
}

}  // namespace

void install_interrupt_handler() {
  ::sem_init(&g_wake, 0, 0);
  std::thread(watchdog).detach();
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return g_interrupted; }

ProgressDisplay::ProgressDisplay() : terminal_(::isatty(STDERR_FILENO) == 1) {}

ProgressDisplay::~ProgressDisplay() {
  if (bar_open_) std::fputs("\n", stderr);
}

ProgressCallback ProgressDisplay::callback() {
  return [this](std::string_view task, double fraction) { return report(task, fraction); };
}

bool ProgressDisplay::report(std::string_view task, double fraction) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  const bool new_task = task != task_;
  if (new_task) {
    task_ = task;
    last_decile_ = -1;
  }
  if (terminal_) {
    auto now = std::chrono::steady_clock::now();
    if (new_task || fraction >= 1.0 || now - last_draw_ > std::chrono::milliseconds(100)) {
      last_draw_ = now;
      constexpr int width = 30;
      int filled = static_cast<int>(fraction * width + 0.5);
      std::string bar(filled, '#');
      bar.resize(width, '.');
      if (new_task && bar_open_) std::fputs("\n", stderr);
      std::fprintf(stderr, "\r[%s] %3d%% %-50.50s", bar.c_str(), static_cast<int>(fraction * 100 + 0.5), task_.c_str());
      std::fflush(stderr);
      bar_open_ = true;
    }
  } else {
    int decile = static_cast<int>(fraction * 10);
    if (decile != last_decile_) {
      last_decile_ = decile;
      std::fprintf(stderr, "%s %d%%\n", task_.c_str(), decile * 10);
    }
  }
  return !g_interrupted;
}

}  // namespace ivorybill::cli
