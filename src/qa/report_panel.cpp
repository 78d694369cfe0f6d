#include "qa/report_panel.h"

#include "qa/headless_display.h"
#include "qa/mesh_render.h"

namespace ivorybill::qa {

ReportImage make_report_panel(const std::filesystem::path& report_dir, const std::string& file,
                              const std::string& caption,
                              const std::function<void(const std::filesystem::path& png)>& draw) {
  ReportImage panel;
  panel.caption = caption;
  try {
    draw(report_dir / file);
    panel.file = file;
  } catch (const DisplayUnavailableError& e) {
    panel.missing = e.what();
    panel.incomplete = true;
  } catch (const NothingToRenderError& e) {
    panel.missing = e.what();
  }
  return panel;
}

}  // namespace ivorybill::qa
