#include "cli/progress_display.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>

#include <fmt/format.h>

namespace ivorybill::cli {
namespace {

std::atomic<bool> g_interrupted{false};

void on_signal(int) { g_interrupted = true; }

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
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
