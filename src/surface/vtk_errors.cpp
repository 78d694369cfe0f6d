#include "surface/vtk_errors.h"

#include <vtkAlgorithm.h>
#include <vtkCommand.h>
#include <vtkExecutive.h>

#include "core/error.h"

namespace ivorybill::surface::detail {
namespace {

void on_event(vtkObject* caller, unsigned long event, void* client, void* call_data) {
  auto* guard = static_cast<VtkFilterGuard*>(client);
  if (event == vtkCommand::ErrorEvent) {
    guard->errors.emplace_back(call_data ? static_cast<const char*>(call_data) : "unknown VTK error");
  } else if (event == vtkCommand::ProgressEvent && guard->progress && !guard->cancelled) {
    const double fraction = call_data ? *static_cast<double*>(call_data) : 0.0;
    if (!guard->progress(guard->task, fraction)) {
      guard->cancelled = true;
      if (auto* algorithm = vtkAlgorithm::SafeDownCast(caller)) algorithm->SetAbortExecute(1);
    }
  }
  // Warnings are observed only so that they do not go to the console; they carry nothing actionable here.
}

}  // namespace

VtkFilterGuard::VtkFilterGuard(vtkAlgorithm* filter, std::string task_name, ProgressCallback progress_callback)
    : task(std::move(task_name)), progress(std::move(progress_callback)), filter_(filter) {
  callback_->SetCallback(on_event);
  callback_->SetClientData(this);
  filter_->AddObserver(vtkCommand::ErrorEvent, callback_);
  filter_->AddObserver(vtkCommand::WarningEvent, callback_);
  filter_->AddObserver(vtkCommand::ProgressEvent, callback_);
  filter_->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, callback_);
}

VtkFilterGuard::~VtkFilterGuard() {
  filter_->RemoveObserver(callback_);
  filter_->GetExecutive()->RemoveObserver(callback_);
}

void VtkFilterGuard::check() const {
  if (cancelled) throw CancelledError("cancelled during " + task);
  if (!errors.empty()) {
    std::string message = task + ": VTK failed:";
    for (const auto& e : errors) message += " " + e;
    throw SolverError(message);
  }
}

}  // namespace ivorybill::surface::detail
