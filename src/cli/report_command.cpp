// ivorybill report RUN_DIR              rebuilds a run's report/index.html from the run directory's files
// ivorybill report RUN_A RUN_B [--out]  writes a comparison of two runs side by side
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "pipeline/run_report_files.h"
#include "qa/run_comparison.h"

namespace ivorybill::cli {
namespace {

struct ReportFlags {
  std::vector<std::string> runs;
  std::string out;
};

}  // namespace

Command add_report_command(CLI::App& app) {
  auto f = std::make_shared<ReportFlags>();
  CLI::App* sub = app.add_subcommand(
      "report", "rebuild the QA report of a run directory, or compare two runs side by side (give two directories)");
  sub->add_option("RUN_DIR", f->runs, "one run directory (rebuild its report) or two (compare them)")
      ->required()
      ->expected(1, 2);
  sub->add_option("--out", f->out, "folder of the comparison (default comparisons/<A>_vs_<B>)");
  return [f]() -> int {
    if (f->runs.size() == 1) {
      pipeline::rebuild_report(f->runs[0]);
      std::printf("report: %s\n", (std::filesystem::path(f->runs[0]) / "report" / "index.html").string().c_str());
      return 0;
    }
    const std::filesystem::path a(f->runs[0]), b(f->runs[1]);
    const std::filesystem::path out =
        f->out.empty() ? std::filesystem::path("comparisons") /
                             (std::filesystem::absolute(a).lexically_normal().filename().string() + "_vs_" +
                              std::filesystem::absolute(b).lexically_normal().filename().string())
                       : std::filesystem::path(f->out);
    qa::RunComparisonResult r = qa::write_run_comparison(a, b, out);
    std::printf("comparison: %s (%d configuration keys differ, %d pictures compared)\n", r.page.string().c_str(),
                r.differing_config_keys, r.compared_images);
    return 0;
  };
}

}  // namespace ivorybill::cli
