// Making one picture of the report without letting a missing picture stop the run: the known reasons
// (no X display on this machine, an empty mesh) become a "missing: why" panel; other errors propagate.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "qa/run_report.h"

namespace ivorybill::qa {

// Calls draw(report_dir / file). On success the panel shows the file; on DisplayUnavailableError it says
// "missing" and marks the report incomplete; on NothingToRenderError (all meshes empty) it says why.
ReportImage make_report_panel(const std::filesystem::path& report_dir, const std::string& file,
                              const std::string& caption,
                              const std::function<void(const std::filesystem::path& png)>& draw);

}  // namespace ivorybill::qa
