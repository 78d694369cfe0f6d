// Progress of long work on the terminal: a redrawn bar when stderr is a terminal, plain lines (one per
// task and per 10%) when it is a log file. Ctrl-C asks the running work to stop cleanly.
#pragma once

#include <chrono>
#include <string>

#include "core/progress.h"

namespace ivorybill::cli {

class ProgressDisplay {
 public:
  ProgressDisplay();
  ~ProgressDisplay();  // ends a bar line that is still open
  ProgressCallback callback();

 private:
  bool report(std::string_view task, double fraction);
  bool terminal_;
  std::string task_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point last_draw_{};
  bool bar_open_ = false;
};

// Installs a SIGINT/SIGTERM handler that makes every ProgressDisplay callback return false, so work stops
// cleanly at its next progress report; a second signal, or work still running 30 s after the first, ends
// the process at once (exit status 128 + the signal).
void install_interrupt_handler();
bool interrupted();

}  // namespace ivorybill::cli
