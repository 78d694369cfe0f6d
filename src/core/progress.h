// Progress and cancellation for long work (OpenVDB's interrupter idea): library code reports
// (task, fraction in [0, 1]); the callback returns false to ask for a stop, and the library then throws
// CancelledError at the next report. An empty callback costs nothing.
#pragma once

#include <functional>
#include <string_view>

namespace ivorybill {

using ProgressCallback = std::function<bool(std::string_view task, double fraction)>;

// Reports progress; throws CancelledError when the callback asks to stop.
void report_progress(const ProgressCallback& progress, std::string_view task, double fraction);

// Maps a sub-task's [0, 1] onto [begin, end] of its parent's progress.
ProgressCallback sub_progress(const ProgressCallback& parent, double begin, double end);

}  // namespace ivorybill
