#include "core/progress.h"

#include <string>

#include "core/error.h"

namespace ivorybill {

void report_progress(const ProgressCallback& progress, std::string_view task, double fraction) {
  if (progress && !progress(task, fraction)) throw CancelledError("cancelled during " + std::string(task));
}

ProgressCallback sub_progress(const ProgressCallback& parent, double begin, double end) {
  if (!parent) return {};
  return [parent, begin, end](std::string_view task, double f) { return parent(task, begin + (end - begin) * f); };
}

}  // namespace ivorybill
