// Internal to the surface target: turns VTK's error-and-return style into exceptions and VTK progress
// events into ProgressCallback reports (a false return aborts the filter and throws CancelledError).
#pragma once

#include <string>
#include <vector>

#include <vtkNew.h>
#include <vtkCallbackCommand.h>

#include "core/progress.h"

class vtkAlgorithm;

namespace ivorybill::surface::detail {

class VtkFilterGuard {
 public:
  // Observes errors, warnings and progress of `filter` (and of its executive) until destroyed.
  VtkFilterGuard(vtkAlgorithm* filter, std::string task, ProgressCallback progress);
  ~VtkFilterGuard();
  VtkFilterGuard(const VtkFilterGuard&) = delete;
  VtkFilterGuard& operator=(const VtkFilterGuard&) = delete;
  // Throws CancelledError if the callback asked to stop, SolverError with VTK's messages on an error.
  void check() const;

  std::vector<std::string> errors;
  std::string task;
  ProgressCallback progress;
  bool cancelled = false;

 private:
  vtkAlgorithm* filter_;
  vtkNew<vtkCallbackCommand> callback_;
};

}  // namespace ivorybill::surface::detail
