// ivorybill report RUN_DIR: rebuilds a run's report/index.html from the files of the run directory.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "pipeline/run_report_files.h"

namespace ivorybill::cli {

Command add_report_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("report", "rebuild the QA report of a run directory (report/index.html)");
  sub->add_option("RUN_DIR", *dir, "a run directory (holds manifest.json)")->required();
  return [dir]() -> int {
    pipeline::rebuild_report(*dir);
    std::printf("report: %s\n", (std::filesystem::path(*dir) / "report" / "index.html").string().c_str());
    return 0;
  };
}

}  // namespace ivorybill::cli
